"""The match covariance's compiled kernels give the numpy path's floats, bit for bit."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from core.config import EngineConfig, MatcherSettings
from core.mapping.engine import Engine
from core.mapping.match_covariance import match_covariance
from core.mapping.moment_kernels import centred_weighted
from core.mapping.scan_matching import ScanMatcher
from core.se2 import between
from core.tours.io import TourReader
from core.tours.samples import resolve_tour

NUMPY = {"kernels": "numpy"}


def test_the_compiled_covariance_surface_gives_the_numpy_covariance_on_real_maps() -> None:
    with TourReader(resolve_tour("stata_floor1")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=1))
        for message in itertools.islice(reader, 3000):
            engine.feed(message)
    for compiled_config in (MatcherSettings(), MatcherSettings(covariance_half_m=0.4)):
        numpy_config = compiled_config.model_copy(update=NUMPY)
        matcher = ScanMatcher(compiled_config)
        pairs = [
            (old, new)
            for old, new in itertools.pairwise(engine.nodes)
            if matcher.can_match(old.local_map, new.local_map)
        ]
        assert len(pairs) >= 5
        for old, new in pairs:
            step = between(old.T_odom_node, new.T_odom_node)
            found = matcher.match(old.local_map, new.local_map, step, (0.3, 0.3, 0.2))
            points = matcher._memo.points(new.local_map)
            field = matcher._memo.field(old.local_map)
            for pose in (found.pose, found.pose + [0.07, -0.04, 0.03]):
                compiled = match_covariance(field, points, pose, 0.01, compiled_config)
                reference = match_covariance(field, points, pose, 0.01, numpy_config)
                assert np.array_equal(compiled, reference)


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=True)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 600).flatmap(
        lambda k: st.tuples(
            arrays(np.float64, (k, 3), elements=finite),
            arrays(np.float64, (3,), elements=finite),
            arrays(np.float64, (k,), elements=st.floats(0.0, 1.0)),
        )
    )
)
def test_centring_is_numpys_broadcast_subtraction_and_product(operands) -> None:
    samples, mean, weights = operands
    centred, weighted = np.empty_like(samples), np.empty_like(samples)
    centred_weighted(samples, mean, weights, (centred, weighted))
    assert np.array_equal(centred, samples - mean)
    assert np.array_equal(weighted, (samples - mean) * weights[:, None])

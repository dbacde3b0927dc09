"""The compiled voxel filter gives the numpy reference's centroids bit for bit, in its order;
a local map's reach (its farthest point) is numpy's norm, and non-finite points are refused."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.config import EngineConfig
from core.mapping.local_maps import (
    LocalMap,
    LocalMapError,
    occupied_voxels,
    reference_voxel_downsample,
    voxel_downsample,
    voxel_keys,
    voxel_union,
)
from core.mapping.match_kernels import frozen_view
from core.mapping.nodes import NodeBuilder
from core.mapping.voxel_kernels import largest_squared_norm
from core.se2 import transform_points
from core.tours.format import ScanMessage
from core.tours.io import TourReader
from core.tours.samples import resolve_tour


def _same(points: np.ndarray, voxel_m: float) -> bool:
    fast, slow = voxel_downsample(points, voxel_m), reference_voxel_downsample(points, voxel_m)
    return fast.shape == slow.shape and fast.tobytes() == slow.tobytes()


@pytest.mark.parametrize("tour", ["offices", "killian_court"])
def test_real_scans_and_their_unions_downsample_as_the_reference(tour: str) -> None:
    # as the front end's submaps: unions of 20 consecutive scans placed by odometry
    scans = []
    with TourReader(resolve_tour(tour)) as reader:
        builder = NodeBuilder(reader.header.laser, 2.0, EngineConfig().local_map_max_range_m)
        for message in itertools.islice(reader, 3000):
            if isinstance(message, ScanMessage) and message.odom is not None:
                odom = (message.odom.x, message.odom.y, message.odom.theta)
                scans.append(transform_points(builder._points_base(message), odom))
    assert len(scans) > 200
    for k in range(0, len(scans) - 20, 7):
        union = np.concatenate(scans[k : k + 20])
        for voxel_m in (0.05, 0.0625, 0.2):
            assert _same(union, voxel_m)


coordinates = st.floats(-50.0, 50.0, allow_nan=False, width=64)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(coordinates, coordinates), min_size=1, max_size=300),
    st.sampled_from([0.01, 0.05, 0.3, 7.0]),
    st.integers(0, 4),
)
def test_any_points_downsample_as_the_reference(points, voxel_m: float, repeats: int) -> None:
    # repeats put many points in one voxel (sums of several) and keys in many hash slots
    array = np.array(points * (1 + repeats), dtype=np.float64)
    assert _same(array, voxel_m)


@pytest.mark.parametrize("voxel_m", [0.05, 0.3])
def test_a_union_of_point_sets_with_their_voxels_downsamples_as_their_concatenation(
    voxel_m: float,
) -> None:
    rng = np.random.default_rng(11)
    parts = [rng.uniform(-3.0, 3.0, (int(rng.integers(0, 60)), 2)) for _ in range(20)]
    union = voxel_union([(part, voxel_keys(part, voxel_m)) for part in parts])
    assert union.tobytes() == voxel_downsample(np.concatenate(parts), voxel_m).tobytes()
    assert voxel_union([(np.zeros((0, 2)), voxel_keys(np.zeros((0, 2)), voxel_m))]).shape == (0, 2)


def test_one_point_empty_input_and_voxel_edges() -> None:
    assert _same(np.array([[0.3, -0.2]]), 0.05)
    assert voxel_downsample(np.zeros((0, 2)), 0.05).shape == (0, 2)
    edges = np.array([[0.0, 0.0], [-0.0, 0.05], [0.05, -1e-17], [-0.05, 0.1], [0.1, 0.1]])
    assert _same(np.repeat(edges, 3, axis=0), 0.05)
    assert len(voxel_downsample(edges, 0.05)) == len(reference_voxel_downsample(edges, 0.05))


@given(
    st.lists(
        st.tuples(
            st.floats(-1e200, 1e200, allow_nan=False, allow_infinity=False),
            st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False),
        ),
        min_size=1,
        max_size=60,
    )
)
@settings(max_examples=200, deadline=None)
def test_a_local_maps_reach_is_numpys_norm_bit_for_bit(pairs: list[tuple[float, float]]) -> None:
    points = np.array(pairs, dtype=np.float64)
    with np.errstate(over="ignore"):  # 1e200 squared is infinite in both
        squared = points[:, 0] * points[:, 0] + points[:, 1] * points[:, 1]
    assert LocalMap(points).max_range_m == float(np.sqrt(np.max(squared)))
    assert largest_squared_norm(frozen_view(points)) == float(np.max(squared))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_local_map_with_a_point_not_finite_is_refused(bad: float) -> None:
    points = np.random.default_rng(3).uniform(-5, 5, (40, 2))
    points[17, 1] = bad
    assert largest_squared_norm(frozen_view(points)) == -1.0
    with pytest.raises(LocalMapError, match="finite"):
        LocalMap(points)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(coordinates, coordinates), min_size=1, max_size=300),
    st.sampled_from([0.01, 0.05, 0.0625, 0.3, 7.0]),
    st.integers(0, 4),
)
def test_the_occupied_voxel_count_is_the_downsamples_length(points, voxel_m, repeats) -> None:
    array = np.array(points * (1 + repeats), dtype=np.float64)
    assert occupied_voxels(array, voxel_m) == len(voxel_downsample(array, voxel_m))
    assert occupied_voxels(np.zeros((0, 2)), voxel_m) == 0

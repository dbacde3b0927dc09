"""The compiled matcher kernels give bit for bit what the numpy reference path gives: the
likelihood field, the pyramid, branch and bound, the covariance surface, and a whole map."""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.config import EngineConfig, MatcherSettings
from core.mapping.branch_and_bound import branch_and_bound
from core.mapping.engine import Engine
from core.mapping.local_maps import LocalMap
from core.mapping.match_grids import (
    all_field_sums,
    likelihood_field,
    point_cells,
    pooled_levels,
)
from core.mapping.match_kernels import _LEVEL_BITS, _LEVEL_MASK, _entry, _sift_down, _sift_up
from core.mapping.scan_matching import ScanMatcher, exhaustive_match
from core.tours.io import TourReader
from core.tours.samples import resolve_tour

NUMPY = {"kernels": "numpy"}


@pytest.mark.parametrize("seed", range(6))
def test_stamped_field_equals_the_distance_transform_field(seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = rng.uniform(-rng.uniform(0.5, 8), rng.uniform(0.5, 8), (rng.integers(1, 400), 2))
    for resolution_m, sigma_m in ((0.05, 0.1), (0.1, 0.2), (0.05, 0.05), (0.07, 0.13)):
        stamped = likelihood_field(points, resolution_m, sigma_m, compiled=True)
        transformed = likelihood_field(points, resolution_m, sigma_m, compiled=False)
        assert np.array_equal(stamped.values, transformed.values)
        assert np.array_equal(stamped.origin_xy, transformed.origin_xy)
        assert stamped.values.max() == 255


def test_compiled_point_cells_are_the_numpy_cells() -> None:
    rng = np.random.default_rng(5)
    field = likelihood_field(rng.uniform(-5, 5, (50, 2)), 0.05, 0.1)
    for _ in range(20):
        points = rng.uniform(-12, 12, (300, 2))
        thetas, t_xy = rng.uniform(-np.pi, np.pi, 40), rng.uniform(-3, 3, 2)
        compiled = point_cells(field, points, thetas, t_xy, compiled=True)
        reference = point_cells(field, points, thetas, t_xy)
        assert all(np.array_equal(a, b) for a, b in zip(compiled, reference))


@pytest.mark.parametrize("top", [0, 1, 3, 5])
def test_pooled_levels_hold_the_window_maximum(top: int) -> None:
    field = likelihood_field(np.random.default_rng(top).uniform(-1, 1, (40, 2)), 0.05, 0.1)
    levels, size = pooled_levels(field, top), 1 << top
    padded = np.zeros((field.values.shape[0] + 2 * size, field.values.shape[1] + 2 * size))
    padded[size:-size, size:-size] = field.values
    for h in range(top + 1):
        pooled = np.zeros_like(levels[h])
        for r in range(levels.shape[1]):
            for c in range(levels.shape[2]):
                pooled[r, c] = padded[r : r + (1 << h), c : c + (1 << h)].max()
        np.testing.assert_array_equal(levels[h], pooled)


@pytest.mark.parametrize(
    ("seed", "half_rc", "max_level"),
    [(0, (6, 9), 6), (1, (30, 4), 4), (2, (0, 0), 2), (3, (45, 40), 6)],
)
def test_compiled_search_equals_the_numpy_search(seed: int, half_rc, max_level: int) -> None:
    rng = np.random.default_rng(seed)
    reference = rng.uniform(-4.0, 4.0, (300, 2))
    query = reference[:120] + rng.normal(0.0, 0.02, (120, 2)) - [0.3, -0.2]
    field = likelihood_field(reference, 0.05, 0.1)
    rows, cols = point_cells(field, query, np.linspace(-0.2, 0.2, 21), np.zeros(2))
    penalty = rng.integers(0, 2000, 21)
    for angle_penalty in (None, penalty):
        fast = branch_and_bound(field, rows, cols, half_rc, max_level, angle_penalty, True)
        slow = branch_and_bound(field, rows, cols, half_rc, max_level, angle_penalty, False)
        assert fast[:4] == slow[:4]


def test_points_on_off_and_across_the_grid_edge_sum_as_the_numpy_path() -> None:
    # a query far wider than the reference: points always on the field, never on it,
    # and on it only at some offsets of the window (the three kinds the kernels sort)
    rng = np.random.default_rng(9)
    field = likelihood_field(rng.uniform(-2.0, 2.0, (200, 2)), 0.05, 0.1)
    query = rng.uniform(-7.0, 7.0, (150, 2))
    rows, cols = point_cells(field, query, np.linspace(-0.3, 0.3, 9), np.array([0.4, -0.3]))
    for half_rc in ((20, 20), (70, 5)):
        fast = branch_and_bound(field, rows, cols, half_rc, 5, None, True)
        assert fast[:4] == branch_and_bound(field, rows, cols, half_rc, 5, None, False)[:4]
    offsets = np.array(list(itertools.product(range(-60, 61, 7), range(-45, 46, 9))))
    assert np.array_equal(
        all_field_sums(field, rows, cols, offsets, compiled=True),
        all_field_sums(field, rows, cols, offsets, compiled=False),
    )


point_sets = st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=12, max_size=80)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    point_sets,
    st.tuples(st.floats(-0.4, 0.4), st.floats(-0.4, 0.4), st.floats(-0.3, 0.3)),
    st.sampled_from([1, 3, 7]),
    st.sampled_from([None, 0.05]),
    st.sampled_from([(0.35, 0.25, 0.15), (1.2, 0.6, 0.3)]),
)
def test_compiled_match_equals_numpy_and_exhaustive(points, offset, levels, sigma, window) -> None:
    reference_points = np.array(points)
    c, s = math.cos(offset[2]), math.sin(offset[2])
    query_points = (reference_points - offset[:2]) @ np.array([[c, -s], [s, c]])
    reference, query = LocalMap(reference_points), LocalMap(query_points)
    config = MatcherSettings(angular_step_rad=0.05, levels=levels, min_points=1)
    compiled = ScanMatcher(config).match(reference, query, (0, 0, 0), window, sigma)
    numpy_path = ScanMatcher(config.model_copy(update=NUMPY)).match(
        reference, query, (0, 0, 0), window, sigma
    )
    slow = exhaustive_match(reference, query, (0, 0, 0), window, config, sigma)
    for other in (numpy_path, slow):
        assert np.array_equal(compiled.pose, other.pose) and compiled.score == other.score
        assert np.array_equal(compiled.covariance, other.covariance)


def test_a_real_tour_maps_identically_on_both_paths() -> None:
    snapshots = []
    for matcher in ({}, NUMPY):
        with TourReader(resolve_tour("stata_floor1")) as reader:
            config = EngineConfig(particles=3, matcher=MatcherSettings(**matcher))
            engine = Engine(reader.header, config)
            for message in itertools.islice(reader, 4000):
                engine.feed(message)
        assert engine.verifier.matches_run > 0
        snapshots.append(engine.snapshot().to_dict())
    assert snapshots[0] == snapshots[1]


@pytest.mark.parametrize(
    ("seed", "half_rc", "budget", "floor", "expected"),
    [  # the heapq-of-tuples kernel's answers (6d938e8), nodes scored included
        (0, (6, 6), 50_000, None, (15, 8, 2, 33001, 267)),
        (1, (12, 9), 50_000, None, (15, 14, 5, 33336, 559)),
        (2, (20, 20), 400, None, (3, 21, 10, 10012, 427)),
        (3, (12, 12), 50_000, 20_000, (15, 14, 8, 32179, 975)),
        (5, (10, 10), 50_000, 40_000, (19, 12, 7, 19816, 51)),
        (6, (30, 30), 2_000, None, (15, 32, 26, 33894, 1063)),
    ],
)
def test_the_array_heap_search_scores_the_nodes_the_tuple_heap_did(
    seed: int, half_rc, budget: int, floor: int | None, expected: tuple
) -> None:
    rng = np.random.default_rng(seed)
    reference = rng.uniform(-3.0, 3.0, (250, 2))
    query = reference[:150] + rng.normal(0.0, 0.03, (150, 2)) + [0.2, -0.1]
    field = likelihood_field(reference, 0.05, 0.1)
    rows, cols = point_cells(field, query, np.linspace(-0.25, 0.25, 31), np.zeros(2))
    penalty = rng.integers(0, 3000, 31)
    found = branch_and_bound(field, rows, cols, half_rc, 6, penalty, True, None, budget, floor)
    assert tuple(found) == expected


entries = st.tuples(st.integers(-(1 << 50), 1 << 50), st.integers(0, _LEVEL_MASK))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(entries, st.booleans()), max_size=120))
def test_the_array_heap_pops_what_heapq_pops_over_rank_level_pairs(steps) -> None:
    # an entry is one int64 ordered as its (rank, level) pair; pushes and pops interleaved
    heap, n_open, reference = np.empty(len(steps) + 1, dtype=np.int64), 0, []
    for (rank, level), pop in steps:
        heap[n_open] = _entry(rank, level)
        _sift_up(heap, n_open)
        n_open += 1
        heapq.heappush(reference, (rank, level))
        if pop:
            top = int(heap[0])
            n_open -= 1
            heap[0] = heap[n_open]
            _sift_down(heap, n_open, 0)
            assert (top >> _LEVEL_BITS, top & _LEVEL_MASK) == heapq.heappop(reference)
    assert n_open == len(reference)

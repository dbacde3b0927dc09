"""The compiled places of the path and the grounder's compiled helpers against numpy.

``lane`` (``place_kernels.lane_mask``) against its numpy formula and ``path_run`` with the
headings passed in against its step-by-step reference, bit for bit; ``any_within``'s sorted
sweep against the all-pairs loop; ``edge_arrays``' compiled directions against
``math.atan2``, special values included; and ``column_kernels.way_past`` against
``way_past_figure``, to rounding wherever it does not say a node is too close to call, on
random paths (rounded ones with ties among them) and the real Stata floor-1 lattice.
"""

from __future__ import annotations

import math

import numpy as np

from core.evaluation.stata_floor import floor_map
from core.language.column_kernels import way_past
from core.language.graph_kernels import _directions, any_within
from core.language.grounding_features import way_past_figure
from core.language.grounding_graph import (
    LANE_HALF_WIDTH_M,
    PLACE_REACH_M,
    WAY_GAP_M,
    WAY_HALF_WIDTH_M,
    WAY_SPREAD,
    lane,
    path_run,
    reference_path_run,
    step_headings,
)


def _numpy_lane(
    xy: np.ndarray, node: int, run: np.ndarray, reach_m: float, half_width_m: float
) -> np.ndarray:
    """``lane`` as numpy wrote it before it was compiled."""
    ends = xy[np.flatnonzero(run)[[0, -1]]]
    axis = ends[1] - ends[0]
    length = float(np.hypot(*axis))
    if length == 0.0:
        return run
    u = axis / length
    offset = xy - xy[node]
    lateral = np.abs(offset[:, 0] * u[1] - offset[:, 1] * u[0])
    return run | ((lateral <= half_width_m) & (np.hypot(offset[:, 0], offset[:, 1]) <= reach_m))


def _paths(rng: np.random.Generator, count: int) -> list[np.ndarray]:
    paths = []
    for trial in range(count):
        steps = rng.normal(size=(int(rng.integers(1, 200)), 2)) * [1.5, 0.3]
        steps[rng.random(len(steps)) < 0.1] *= -1.0  # turns and doubling back
        if trial % 4 == 0:
            steps = np.round(steps, 1)  # ties: equal steps, nodes exactly on an axis
        if trial % 7 == 0:
            steps[rng.random(len(steps)) < 0.2] = 0.0  # the robot stood still
        paths.append(np.cumsum(steps, axis=0) + rng.normal(size=2) * 50.0)
    return paths


def test_path_run_and_lane_are_their_numpy_references_to_the_bit() -> None:
    rng = np.random.default_rng(21)
    lattice = floor_map(1).graph.xy_m
    for xy in [*_paths(rng, 300), lattice]:
        headings = step_headings(xy)
        for node in {0, len(xy) - 1, int(rng.integers(0, len(xy)))}:
            for reach, width in ((5.0, 0.5), (PLACE_REACH_M, LANE_HALF_WIDTH_M)):
                run = reference_path_run(xy, node, reach)
                assert np.array_equal(path_run(xy, node, reach, headings=headings), run)
                expected = _numpy_lane(xy, node, run, reach, width)
                assert np.array_equal(lane(xy, node, reach, width), expected)
                assert np.array_equal(lane(xy, node, reach, width, run=run), expected)


def test_any_within_sweeps_to_the_same_answer_as_every_pair() -> None:
    rng = np.random.default_rng(22)
    for trial, xy in enumerate(_paths(rng, 300)):
        of = xy[rng.random(len(xy)) < 0.3]
        if trial % 5 == 0:
            of = of + np.round(rng.normal(size=of.shape)) * 0.5
        radius = float(rng.choice([0.0, 1.0, 3.0, rng.uniform(0.0, 10.0)]))
        expected = (np.linalg.norm(xy[:, None, :] - of[None, :, :], axis=2) <= radius).any(axis=1)
        assert np.array_equal(any_within(xy, np.ascontiguousarray(of), radius), expected)
    # exactly at the radius, along the axes and off them
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, -3.0], [3 * math.cos(1.0), 3 * math.sin(1.0)]])
    for k in range(len(xy)):
        expected = np.linalg.norm(xy - xy[k], axis=1) <= 3.0
        assert np.array_equal(any_within(xy, xy[[k]], 3.0), expected)


def test_edge_directions_are_math_atan2_special_values_included() -> None:
    rng = np.random.default_rng(23)
    special = np.array([0.0, -0.0, 1e-320, -1e-320, 1.0, -1.0, np.inf, -np.inf, np.nan])
    grid_x, grid_y = np.meshgrid(special, special)
    dx = np.concatenate([rng.normal(size=100_000) * 30.0, grid_x.ravel()])
    dy = np.concatenate([rng.normal(size=100_000) * 30.0, grid_y.ravel()])
    ahead, back = _directions(dx, dy)
    expected_ahead = np.array(list(map(math.atan2, dy.tolist(), dx.tolist())))
    expected_back = np.array(list(map(math.atan2, (-dy).tolist(), (-dx).tolist())))
    for got, expected in ((ahead, expected_ahead), (back, expected_back)):
        same = (got == expected) & (np.signbit(got) == np.signbit(expected))
        assert np.all(same | (np.isnan(got) & np.isnan(expected)))


def test_way_past_is_way_past_figure_to_rounding_unless_too_close_to_call() -> None:
    rng = np.random.default_rng(24)
    called = 0
    lattice = floor_map(1).graph.xy_m
    for trial, xy in enumerate([*_paths(rng, 400), lattice]):
        xy = np.ascontiguousarray(xy)
        robot = int(rng.integers(0, len(xy)))
        heading = float(rng.uniform(-4.0, 4.0)) if trial % 3 else (trial % 4) * math.pi / 2
        got, fragile = way_past(xy, robot, heading, WAY_HALF_WIDTH_M, WAY_SPREAD, WAY_GAP_M)
        if fragile:
            continue
        called += 1
        expected = way_past_figure(xy, robot, heading)
        assert np.max(np.abs(got - expected)) <= 1e-12 * (1.0 + np.max(np.abs(expected)))
    assert called > 300

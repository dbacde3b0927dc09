"""The compiled pair features are the numpy formulation's, bit for bit (-0.0 included).

``reference_landmarks_features`` is ``landmarks_features`` as it was written in numpy over
(L, n) arrays (``_assemble`` broadcasting a landmark's quantities along one axis and a
figure's along the other); the compiled loop must give the same bytes on the real Stata
floor-1 lattice and on random graphs with unreachable parts, landmarks at the robot's
node and figures at the landmarks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.evaluation.stata_floor import floor_map
from core.language.feature_kernels import N_FEATURES, _clip, _sum2
from core.language.grounding_features import (
    FEATURE_NAMES,
    _assemble,
    _robot_legs,
    landmarks_features,
    way_past_figure,
)
from core.language.grounding_graph import (
    GroundingGraph,
    ShortestPathForest,
    shortest_path_forest,
    shortest_path_tree,
)
from core.se2 import wrap_angle


def reference_landmarks_features(
    graph: GroundingGraph,
    r: int,
    heading_rad: float,
    forest: ShortestPathForest,
    robot_dist_m: np.ndarray,
) -> np.ndarray:
    xy, n = graph.xy_m, graph.n_nodes
    sources, first, turn = forest.sources, forest.first, forest.turn_rad
    into_l, turn_before = _robot_legs(xy, r, heading_rad, forest)
    onward = first >= 0
    out = xy[np.where(onward, first, sources[:, None])] - xy[sources][:, None, :]
    turn_at_l = np.abs(wrap_angle(np.arctan2(out[..., 1], out[..., 0]) - into_l[:, None]))
    turn_after = np.where(onward, turn + turn_at_l, 0.0)
    nodes = np.arange(n)
    column = (slice(None), None)
    return _assemble(
        xy[r],
        heading_rad,
        xy[sources][:, None, :],
        into_l[column],
        xy[None],
        forest.dist_m[:, r][column],
        forest.dist_m,
        robot_dist_m[None],
        turn_before[column],
        turn_after,
        nodes[None, :] == sources[:, None],
        (nodes == r)[None],
        way_past_figure(xy, r, heading_rad)[None],
    )


def _random_graph(rng: np.random.Generator) -> GroundingGraph:
    """A random walk's chain with extra edges, and a few nodes cut off from it."""
    n = int(rng.integers(2, 120))
    xy = np.cumsum(rng.normal(size=(n, 2)) * 2.0, axis=0)
    if rng.random() < 0.5:
        xy[rng.integers(0, n)] = xy[0]  # two nodes at one place: zero-length vectors
    cut = int(rng.integers(0, 4))
    chain = [(i, i + 1) for i in range(n - 1 - cut)]
    extra = [tuple(int(v) for v in rng.integers(0, n - cut, 2)) for _ in range(n // 3)]
    return GroundingGraph(xy, tuple(chain + extra))


@pytest.fixture(scope="module")
def graphs() -> list[GroundingGraph]:
    rng = np.random.default_rng(21)
    return [floor_map(1).graph] + [_random_graph(rng) for _ in range(60)]


def test_compiled_pair_features_are_the_numpy_ones_to_the_bit(graphs) -> None:
    rng = np.random.default_rng(5)
    assert N_FEATURES == len(FEATURE_NAMES)
    cut_off = 0
    for graph in graphs:
        robot = int(rng.integers(0, graph.n_nodes))
        robot_tree = shortest_path_tree(graph, robot)
        reachable = np.flatnonzero(np.isfinite(robot_tree.dist_m))
        landmarks = rng.choice(reachable, min(len(reachable), 10), replace=False)
        landmarks = np.concatenate([landmarks, [robot]])  # the robot's own node too
        forest = shortest_path_forest(graph, landmarks)
        for heading in (float(rng.uniform(-math.pi, math.pi)), math.pi, -math.pi, 0.0):
            fast = landmarks_features(graph, robot, heading, forest, robot_tree.dist_m)
            slow = reference_landmarks_features(graph, robot, heading, forest, robot_tree.dist_m)
            assert fast.shape == slow.shape == (len(landmarks), graph.n_nodes, N_FEATURES)
            assert fast.tobytes() == slow.tobytes()
        cut_off += int(not np.isfinite(robot_tree.dist_m).all())
    assert cut_off >= 10  # unreachable figures (infinite path lengths) are among the cases


def test_clip_and_pair_sums_keep_numpys_semantics() -> None:
    cases = [(-0.0, 0.0, 6.0), (0.0, -0.0, 6.0), (7.0, 0.0, 6.0), (-7.0, -6.0, 6.0), (2.5, 0, 6)]
    for x, low, high in cases:
        expected = np.clip(np.array([[x, x]]), low, high)[0, 0]
        assert np.float64(_clip(x, low, high)).tobytes() == expected.tobytes()
    assert math.isnan(_clip(math.nan, 0.0, 1.0))
    for a, b in [(-0.0, -0.0), (-0.0, 0.0), (1.5, -0.0), (0.1, 0.2), (-3.0, 3.0)]:
        expected = np.sum(np.array([[[a, b]] * 3] * 2), axis=-1)[1, 2]
        assert np.float64(_sum2(a, b)).tobytes() == expected.tobytes()

"""The batched pieces of the grounding features give the per-item values, bit for bit.

``shortest_path_forest`` against one ``shortest_path_tree`` per source, ``_robot_legs``
(every landmark's robot → landmark leg at once) against ``_robot_leg`` per landmark tree,
``way_past_figure`` against its formula written out, ``lane`` given the run against
``lane`` finding it, and the graph's edges (Python ints, in order) however given, on the
real Stata floor-1 lattice and on random graphs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.evaluation.stata_floor import floor_map
from core.language.grounding_features import (
    _robot_leg,
    _robot_legs,
    landmarks_features,
    way_past_figure,
)
from core.language.grounding_graph import (
    WAY_HALF_WIDTH_M,
    WAY_SPREAD,
    GroundingGraph,
    lane,
    path_run,
    shortest_path_forest,
    shortest_path_tree,
    way_ahead,
)


def _random_graph(rng: np.random.Generator) -> GroundingGraph:
    n = int(rng.integers(2, 150))
    xy = np.cumsum(rng.normal(size=(n, 2)) * 2.0, axis=0)
    chain = [(i, i + 1) for i in range(n - 1)]
    extra = [tuple(int(v) for v in rng.integers(0, n, 2)) for _ in range(int(rng.integers(0, n)))]
    return GroundingGraph(xy, tuple(chain + extra))


@pytest.fixture(scope="module")
def graphs() -> list[GroundingGraph]:
    rng = np.random.default_rng(13)
    return [floor_map(1).graph] + [_random_graph(rng) for _ in range(40)]


def test_robot_legs_are_each_landmarks_robot_leg(graphs) -> None:
    """... from a compiled forest that is the landmarks' trees, with the same features."""
    rng = np.random.default_rng(2)
    for graph in graphs:
        robot = int(rng.integers(0, graph.n_nodes))
        reachable = np.flatnonzero(np.isfinite(shortest_path_tree(graph, robot).dist_m))
        landmarks = rng.choice(reachable, min(len(reachable), 12), replace=False)
        landmarks = np.concatenate([landmarks, [robot]])  # the robot's own node too
        trees = [shortest_path_tree(graph, int(k)) for k in landmarks]
        heading = float(rng.uniform(-math.pi, math.pi))
        forest = shortest_path_forest(graph, landmarks)
        for name in ("dist_m", "prev", "first", "turn_rad"):  # the forest is the trees
            stacked = np.stack([getattr(t, name) for t in trees])
            assert getattr(forest, name).dtype == stacked.dtype
            assert np.array_equal(getattr(forest, name), stacked), name
        assert np.array_equal(forest.sources, landmarks)
        into, turns = _robot_legs(graph.xy_m, robot, heading, forest)
        assert np.array_equal(
            landmarks_features(graph, robot, heading, forest, trees[-1].dist_m),
            landmarks_features(graph, robot, heading, trees, trees[-1].dist_m),
        )
        expected = [_robot_leg(graph.xy_m, robot, heading, t) for t in trees]
        assert into.tolist() == [e[0] for e in expected]
        assert turns.tolist() == [e[1] for e in expected]


def test_way_past_figure_is_its_formula(graphs) -> None:
    rng = np.random.default_rng(4)
    for graph in graphs:
        xy, robot = graph.xy_m, int(rng.integers(0, graph.n_nodes))
        heading_rad = float(rng.uniform(-math.pi, math.pi))
        along, way = way_ahead(xy, robot, heading_rad)
        heading = np.array([math.cos(heading_rad), math.sin(heading_rad)])
        offset = xy - xy[robot]
        lateral = np.abs(offset[:, 0] * heading[1] - offset[:, 1] * heading[0])
        aside = np.maximum(lateral - (WAY_HALF_WIDTH_M + WAY_SPREAD * np.maximum(along, 0.0)), 0)
        expected = (float(along[way].max()) if way.any() else 0.0) - along + aside
        assert np.array_equal(way_past_figure(xy, robot, heading_rad), expected)


def test_lane_given_the_run_is_lane(graphs) -> None:
    for graph in graphs:
        for node in range(0, graph.n_nodes, 7):
            run = path_run(graph.xy_m, node)
            assert np.array_equal(lane(graph.xy_m, node, run=run), lane(graph.xy_m, node))


def test_edges_are_python_ints_in_order_however_given() -> None:
    xy = np.arange(12.0).reshape(6, 2)
    pairs = [(0, 1), (1, 2), (np.int64(4), np.int32(2)), (5, 3)]
    for given in (tuple(pairs), pairs, np.array(pairs)):
        graph = GroundingGraph(xy, given)  # type: ignore[arg-type]
        assert graph.edges == ((0, 1), (1, 2), (4, 2), (5, 3))
        assert all(type(v) is int for edge in graph.edges for v in edge)
    assert GroundingGraph(xy, ()).edges == () and len(GroundingGraph(xy, ()).csr[1]) == 0

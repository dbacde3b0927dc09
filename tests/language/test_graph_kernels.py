"""The compiled graph searches give the Python references' arrays, bit for bit.

``shortest_path_tree`` (numba Dijkstra) against ``reference_shortest_path_tree``,
``relation_geometry._multi_source_dist`` against a heapq Dijkstra, ``within`` against the
numpy distance matrix and ``path_run`` against its step-by-step reference, on the real
Stata floor-1 lattice and on random graphs with ties (integer coordinates).
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from core.evaluation.stata_floor import floor_map
from core.language.grounding_graph import (
    GroundingGraph,
    path_run,
    reference_path_run,
    reference_shortest_path_tree,
    shortest_path_tree,
    within,
)
from core.language.relation_geometry import _multi_source_dist


def _random_graph(rng: np.random.Generator, ties: bool) -> GroundingGraph:
    n = int(rng.integers(1, 200))
    xy = rng.normal(size=(n, 2)) * 20.0
    if ties:
        xy = np.round(xy)
    chain = [(i, i + 1) for i in range(n - 1) if rng.random() < 0.9]
    extra = [
        tuple(int(v) for v in rng.integers(0, n, 2)) for _ in range(int(rng.integers(0, 2 * n)))
    ]
    return GroundingGraph(xy, tuple(chain + extra))


def _assert_same_tree(graph: GroundingGraph, source: int) -> None:
    found, expected = shortest_path_tree(graph, source), reference_shortest_path_tree(graph, source)
    assert found.source == expected.source
    for name in ("dist_m", "prev", "first", "turn_rad"):
        a, b = getattr(found, name), getattr(expected, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name


def _reference_neighbours(graph: GroundingGraph) -> list[list[tuple[int, float, float]]]:
    """The graph's edge lists as its first version built them, edge by edge."""
    lists: list[list[tuple[int, float, float]]] = [[] for _ in range(graph.n_nodes)]
    for i, j in graph.edges:
        dx, dy = graph.xy_m[j] - graph.xy_m[i]
        length, angle = math.hypot(dx, dy), math.atan2(dy, dx)
        lists[i].append((j, length, angle))
        lists[j].append((i, length, math.atan2(-dy, -dx)))
    return lists


def _reference_multi_source(graph: GroundingGraph, sources: np.ndarray) -> np.ndarray:
    dist = np.full(graph.n_nodes, math.inf)
    heap = [(0.0, int(s)) for s in sources]
    dist[sources] = 0.0
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, length, _ in graph.neighbours[u]:
            if d + length < dist[v]:
                dist[v] = d + length
                heapq.heappush(heap, (d + length, v))
    return dist


@pytest.fixture(scope="module")
def lattice() -> GroundingGraph:
    return floor_map(1).graph


def test_edge_lists_are_those_built_edge_by_edge(lattice) -> None:
    rng = np.random.default_rng(3)
    for graph in [lattice] + [_random_graph(rng, ties=k % 2 == 0) for k in range(40)]:
        expected = _reference_neighbours(graph)
        assert [list(edges) for edges in graph.neighbours] == expected
        indptr, target, length, angle = graph.csr
        flat = [edge for edges in expected for edge in edges]
        assert np.array_equal(np.diff(indptr), [len(edges) for edges in expected])
        assert target.tolist() == [e[0] for e in flat] and length.tolist() == [e[1] for e in flat]
        assert angle.tolist() == [e[2] for e in flat]


def test_compiled_dijkstra_matches_the_reference_on_the_stata_lattice(lattice) -> None:
    for source in range(0, lattice.n_nodes, 37):
        _assert_same_tree(lattice, source)
    sources = np.arange(0, lattice.n_nodes, 50)
    assert np.array_equal(
        _multi_source_dist(lattice, sources), _reference_multi_source(lattice, sources)
    )


def test_compiled_dijkstra_matches_the_reference_on_random_graphs_with_ties() -> None:
    rng = np.random.default_rng(7)
    for trial in range(150):
        graph = _random_graph(rng, ties=trial % 2 == 0)
        for source in {0, graph.n_nodes - 1, int(rng.integers(0, graph.n_nodes))}:
            _assert_same_tree(graph, source)
        sources = np.flatnonzero(rng.random(graph.n_nodes) < 0.1)
        if len(sources):
            sources = np.concatenate([sources, sources[:1]])  # a repeated source too
            expected = _reference_multi_source(graph, sources)
            assert np.array_equal(_multi_source_dist(graph, sources), expected)


def test_a_negative_source_counts_from_the_end_and_an_unknown_one_is_refused(lattice) -> None:
    tail = shortest_path_tree(lattice, -1)
    assert np.array_equal(tail.dist_m, shortest_path_tree(lattice, lattice.n_nodes - 1).dist_m)
    with pytest.raises(IndexError):
        shortest_path_tree(lattice, lattice.n_nodes)


def _reference_within(xy: np.ndarray, of: np.ndarray, radius_m: float) -> np.ndarray:
    if not of.any():
        return np.zeros(len(xy), dtype=bool)
    return np.linalg.norm(xy[:, None, :] - xy[None, of, :], axis=2).min(axis=1) <= radius_m


def test_within_matches_the_distance_matrix_even_at_the_boundary(lattice) -> None:
    rng = np.random.default_rng(11)
    cases = [lattice.xy_m] + [np.round(rng.normal(size=(150, 2)) * 10.0, 1) for _ in range(30)]
    for xy in cases:
        of = rng.random(len(xy)) < 0.2
        distances = np.linalg.norm(xy[:, None, :] - xy[None, of, :], axis=2).ravel()
        radii = [0.0, 2.1, 5.0, 10.0, *rng.choice(distances, 4)]
        for radius in radii + [float(np.nextafter(r, 0.0)) for r in radii]:
            assert np.array_equal(
                within(xy, of, float(radius)), _reference_within(xy, of, float(radius))
            )
    assert not within(lattice.xy_m, np.zeros(lattice.n_nodes, dtype=bool), 5.0).any()


def test_path_run_matches_its_step_by_step_reference() -> None:
    rng = np.random.default_rng(5)
    for trial in range(400):
        steps = np.abs(rng.normal(size=(int(rng.integers(1, 120)), 2))) * [1.5, 0.1]
        steps[rng.random(len(steps)) < 0.1] *= -1.0  # turns and doubling back
        xy = np.cumsum(np.round(steps, 1) if trial % 3 == 0 else steps, axis=0)
        for node in {0, len(xy) - 1, int(rng.integers(0, len(xy)))}:
            for reach in (5.0, 20.0):
                expected = reference_path_run(xy, node, reach)
                assert np.array_equal(path_run(xy, node, reach), expected)
    xy = np.cumsum(np.ones((10, 2)), axis=0)
    assert np.array_equal(path_run(xy, -2), reference_path_run(xy, -2))

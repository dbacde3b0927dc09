"""The corpus worlds: each sample route as the engine's topology, nodes in their regions."""

from __future__ import annotations

import numpy as np
import pytest

from core.language.training.worlds import NODE_SPACING_M, load_tour_worlds


def test_route_topology_is_a_chain_plus_free_revisits() -> None:
    [(tw, entries)] = load_tour_worlds(only={"offices"})
    graph = tw.graph
    steps = np.hypot(*np.diff(graph.xy_m, axis=0).T)
    assert np.all(steps <= NODE_SPACING_M + 1e-9) and np.median(steps) == pytest.approx(2.0)
    chain = {(i, i + 1) for i in range(graph.n_nodes - 1)}
    revisits = [e for e in graph.edges if e not in chain]
    assert chain <= set(graph.edges) and len(revisits) > 10
    assert all(np.hypot(*(graph.xy_m[i] - graph.xy_m[j])) <= 2.5 for i, j in revisits)
    assert np.mean(tw.region >= 0) > 0.8
    assert {e.meaning.relation for e in entries} >= {"down", "near", "next to"}


def test_headings_follow_the_route_and_regions_name_their_nodes() -> None:
    [(tw, _)] = load_tour_worlds(only={"offices"})
    step = np.diff(tw.graph.xy_m, axis=0)
    np.testing.assert_allclose(tw.heading_rad[:-1], np.arctan2(step[:, 1], step[:, 0]))
    region = tw.regions[int(tw.region[0])]
    assert 0 in tw.nodes_of(region.id) and len(tw.nodes_of("no such region")) == 0

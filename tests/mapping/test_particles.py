"""Particles: resampling keeps the weighted distribution; copies share nothing mutable."""

from __future__ import annotations

import numpy as np
import pytest

from core.mapping.labels import NodeLabels
from core.mapping.particles import (
    Edge,
    Particle,
    effective_sample_size,
    mark_shared,
    merge_states,
    normalized_weights,
    split_writers,
    systematic_resample,
)
from core.mapping.pose_graph import Constraint, PoseGraph


def make_particle() -> Particle:
    particle = Particle(PoseGraph(np.zeros(3)), NodeLabels())
    particle.labels.add_node()
    for j in (1, 2):
        particle.pose_graph.add_node(Constraint(j - 1, j, np.array([1.0, 0, 0]), np.eye(3) * 0.01))
        particle.labels.add_node()
        particle.add_edge(Edge.between(j - 1, j, "temporal"))
    particle.labels.observe(0, 0, 1.0)
    particle.queue.append("the lab is down the hall")
    return particle


def test_systematic_resampling_keeps_the_distribution() -> None:
    weights = np.array([0.5, 0.25, 0.125, 0.125])
    rng = np.random.default_rng(3)
    counts = np.zeros(4)
    for _ in range(2000):
        counts += np.bincount(systematic_resample(weights, rng.random()), minlength=4)
    np.testing.assert_allclose(counts / counts.sum(), weights, atol=0.005)
    # systematic: each particle is drawn floor(N w) or ceil(N w) times, never more
    for _ in range(50):
        drawn = np.bincount(systematic_resample(weights, rng.random()), minlength=4)
        assert np.all(np.abs(drawn - 4 * weights) < 1.0)


def test_effective_sample_size_and_normalization() -> None:
    assert effective_sample_size(np.full(10, 0.1)) == pytest.approx(10.0)
    assert effective_sample_size(np.array([1.0, 0, 0])) == pytest.approx(1.0)
    weights = normalized_weights(np.array([-1000.0, -1000.0 + np.log(3)]))
    np.testing.assert_allclose(weights, [0.25, 0.75])


def test_copies_share_nothing_mutable() -> None:
    original = make_particle()
    twin = original.copy()
    for name in ("pose_graph", "labels", "edges", "queue", "_pairs", "_pair_list"):
        assert getattr(twin, name) is not getattr(original, name)
    assert twin.pose_graph._isam is not original.pose_graph._isam
    assert twin.labels._counts is not original.labels._counts
    twin.pose_graph.add_constraints([Constraint(0, 2, np.array([5.0, 5.0, 0]), np.eye(3) * 1e-4)])
    twin.labels.observe(1, 3, 2.0)
    twin.add_edge(Edge.between(0, 2, "semantic"))
    twin.queue.clear()
    twin.log_weight = -5.0
    fresh = make_particle()
    np.testing.assert_allclose(original.pose_graph.poses(), fresh.pose_graph.poses())
    np.testing.assert_allclose(original.labels.alphas(4), fresh.labels.alphas(4))
    assert original.edges == fresh.edges and not original.has_edge(0, 2)
    assert original.edge_pairs() == ((0, 1), (1, 2))
    assert (
        twin.edge_pairs()
        == tuple((e.i, e.j) for e in twin.edges)
        == (*original.edge_pairs(), (0, 2))
    )
    assert original.queue == ["the lab is down the hall"] and original.log_weight == 0.0
    # the neighbour sets are immutable, so the copy's own dict of them shares nothing
    assert twin._adjacent is not original._adjacent
    assert all(isinstance(others, frozenset) for others in twin._adjacent.values())
    assert original.unconnected(0, 3).tolist() == [True, False, True]
    assert twin.unconnected(0, 3).tolist() == [True, False, False]


def test_shared_copies_split_before_either_writes() -> None:
    original = make_particle()
    twins = [original.copy(share_pose_graph=True) for _ in range(3)]
    assert all(t.pose_graph is original.pose_graph and t.graph_shared for t in twins)
    assert twins[0].labels is not original.labels  # only the pose graph is shared
    loop = Constraint(0, 2, np.array([1.9, 0.1, 0.0]), np.eye(3) * 1e-3)
    writes = [(), ("loop",), ("loop",)]
    writers = split_writers(twins, writes)
    assert writers == [0, 1]  # one per distinct graph: twins 1 and 2 write the same edge
    assert twins[0].pose_graph is not twins[1].pose_graph is twins[2].pose_graph
    assert not twins[0].graph_shared and twins[1].graph_shared
    twins[1].pose_graph.add_constraints([loop])
    np.testing.assert_array_equal(twins[2].pose_graph.poses(), twins[1].pose_graph.poses())
    assert not np.array_equal(twins[0].pose_graph.poses(), twins[1].pose_graph.poses())
    own = twins[2].writable_pose_graph()
    assert own is not twins[1].pose_graph and not twins[2].graph_shared
    mark_shared(twins)
    assert [t.graph_shared for t in twins] == [False, False, False]


def test_graphs_in_one_state_merge_into_one_object() -> None:
    """Distinct objects in one state (each particle's own start, or copies that agree) hold
    one graph from then on; a graph in another state, or one whose cache of marginals
    differs, keeps its own object."""
    particles = [make_particle() for _ in range(4)]
    particles[1].pose_graph.marginal_covariances()  # the same state, another cache
    step = Constraint(2, 3, np.array([1.0, 0, 0]), np.eye(3) * 0.01)
    particles[3].pose_graph.add_node(step)  # another state
    before = [p.pose_graph.poses() for p in particles]
    merge_states(particles)
    assert particles[2].pose_graph is particles[0].pose_graph
    assert particles[0].graph_shared and particles[2].graph_shared
    assert len({id(p.pose_graph) for p in particles}) == 3
    assert not particles[1].graph_shared and not particles[3].graph_shared
    for p, poses in zip(particles, before):
        np.testing.assert_array_equal(p.pose_graph.poses(), poses)
    # writing to one merged holder first gives it its own object (``split_writers``)
    edge = Constraint(0, 2, np.array([2.0, 0, 0]), np.eye(3) * 0.01)
    writers = split_writers(particles, [(), (), ("edge",), ()])
    particles[2].pose_graph.add_constraints([edge])
    assert 2 in writers and particles[2].pose_graph is not particles[0].pose_graph
    assert particles[0].pose_graph.state_key != particles[2].pose_graph.state_key


def test_unconnected_masks_only_neighbours_below_the_count() -> None:
    particle = make_particle()  # edges (0, 1), (1, 2)
    assert particle.unconnected(2, 1).tolist() == [True]  # its neighbour 1 is not counted
    assert particle.unconnected(2, 2).tolist() == [True, False]
    assert particle.unconnected(7, 3).tolist() == [True, True, True]  # no edges at all
    assert particle.unconnected(1, 0).tolist() == []

"""The metric layer: iSAM2 estimates, marginals and independent copies."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.mapping.pose_graph import Constraint, PoseGraph

STEP_COV = np.diag([0.01, 0.02, 0.001])


def chain(n: int, step=(1.0, 0.0, math.pi / 2)) -> PoseGraph:
    graph = PoseGraph((0.0, 0.0, 0.0))
    for j in range(1, n):
        graph.add_node(Constraint(j - 1, j, np.array(step), STEP_COV))
    return graph


def test_chain_integrates_the_steps() -> None:
    poses = chain(5).poses()
    assert poses.shape == (5, 3)
    np.testing.assert_allclose(poses[4, :2], [0.0, 0.0], atol=1e-9)  # four right angles
    np.testing.assert_allclose(poses[2], [1.0, 1.0, math.pi], atol=1e-9)


def test_relative_covariance_of_one_step_is_its_measurement() -> None:
    mean, covariance = chain(3).relative(1, 2)
    np.testing.assert_allclose(mean, [1.0, 0.0, math.pi / 2], atol=1e-9)
    np.testing.assert_allclose(covariance, STEP_COV, atol=1e-6)


def test_uncertainty_grows_along_the_chain_and_shrinks_at_loop_closure() -> None:
    graph = chain(5)
    before = np.trace(graph.marginal_covariance(4)[:2, :2])
    assert before > np.trace(graph.marginal_covariance(1)[:2, :2])
    graph.add_constraints([Constraint(0, 4, np.array([0.0, 0.0, 0.0]), STEP_COV / 10)])
    assert np.trace(graph.marginal_covariance(4)[:2, :2]) < before / 3


def test_loop_closure_pulls_a_drifted_chain() -> None:
    graph = chain(5, step=(1.0, 0.0, math.pi / 2 + 0.05))
    drifted = np.hypot(*graph.pose(4)[:2])
    graph.add_constraints([Constraint(0, 4, np.zeros(3), np.diag([1e-4, 1e-4, 1e-5]))])
    assert np.hypot(*graph.pose(4)[:2]) < drifted / 10


def test_copies_share_nothing() -> None:
    original = chain(4)
    twin = original.copy()
    twin.add_constraints([Constraint(0, 3, np.array([5.0, 5.0, 0.0]), STEP_COV / 100)])
    twin.add_node(Constraint(3, 4, np.array([1.0, 0.0, 0.0]), STEP_COV))
    assert original.node_count == 4 and twin.node_count == 5
    np.testing.assert_allclose(original.poses(), chain(4).poses())
    poses = original.poses()
    poses[:] = 99.0
    assert original.pose(0)[0] == pytest.approx(0.0)


def test_new_node_must_be_next() -> None:
    with pytest.raises(ValueError, match="new node must be 2"):
        chain(2).add_node(Constraint(0, 3, np.zeros(3), STEP_COV))


def test_cached_marginals_match_fresh_ones_after_loop_closure() -> None:
    graph = chain(6)
    cached = graph.marginal_covariances()
    np.testing.assert_allclose(cached[5], graph.marginal_covariance(5))
    graph.add_constraints([Constraint(0, 5, np.array([1.0, 0.0, math.pi / 2]), STEP_COV)])
    graph.add_node(Constraint(5, 6, np.array([1.0, 0.0, 0.0]), STEP_COV))
    fresh = np.array([graph.marginal_covariance(k) for k in range(7)])
    np.testing.assert_allclose(graph.marginal_covariances(), fresh, atol=1e-12)

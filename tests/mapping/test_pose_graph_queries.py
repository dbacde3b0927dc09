"""The pose graph's cheaper queries: estimates read only when needed, and relative priors
for several pairs from one joint covariance."""

from __future__ import annotations

import math

import gtsam
import numpy as np
import pytest

from core.mapping.pose_graph import PRIOR_SIGMAS, Constraint, PoseGraph

STEP = np.array([1.0, 0.0, 2 * math.pi / 30 + 0.01])  # a circle of 30 steps, drifting
STEP_COV = np.diag([0.01, 0.02, 0.001])
CLOSE_COV = np.diag([0.004, 0.004, 0.0004])


def loops(n: int = 75) -> list[tuple[Constraint, list[Constraint]]]:
    """Temporal edges round and round a circle, each lap closing on the last one."""
    steps = []
    for j in range(1, n):
        extra = []
        if j >= 30 and j % 4 == 0:  # back where node j - 30 was
            extra = [Constraint(j - 30, j, np.array([0.05, -0.02, 0.01]), CLOSE_COV)]
        steps.append((Constraint(j - 1, j, STEP, STEP_COV), extra))
    return steps


def test_poses_are_the_estimate_after_every_update_however_rarely_read() -> None:
    """The old path: iSAM2's full estimate taken after every update, in plain GTSAM."""
    isam, reference = gtsam.ISAM2(), []
    graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
    graph.add(
        gtsam.PriorFactorPose2(0, gtsam.Pose2(), gtsam.noiseModel.Diagonal.Sigmas(PRIOR_SIGMAS))
    )
    values.insert(0, gtsam.Pose2())
    isam.update(graph, values)
    poses = gtsam.utilities.extractPose2(isam.calculateEstimate())
    read_often, read_rarely = PoseGraph(np.zeros(3)), PoseGraph(np.zeros(3))
    for k, (temporal, extra) in enumerate(loops()):
        guess = gtsam.Pose2(*poses[temporal.i]).compose(gtsam.Pose2(*temporal.T_i_j))
        for constraints in ([temporal], extra):  # add_node, then add_constraints
            if not constraints:
                continue
            graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
            for c in constraints:
                noise = gtsam.noiseModel.Gaussian.Covariance(c.covariance)
                graph.add(gtsam.BetweenFactorPose2(c.i, c.j, gtsam.Pose2(*c.T_i_j), noise))
            if constraints[0] is temporal:
                values.insert(temporal.j, guess)
            isam.update(graph, values)
            poses = gtsam.utilities.extractPose2(isam.calculateEstimate())
        reference.append(np.asarray(poses).copy())
        for twin in (read_often, read_rarely):
            twin.add_node(temporal)
            twin.add_constraints(extra)
        np.testing.assert_array_equal(read_often.poses(), reference[-1])
        if k % 9 == 0:
            np.testing.assert_array_equal(read_rarely.pose(temporal.j), reference[-1][-1])
    np.testing.assert_array_equal(read_rarely.poses(), reference[-1])


def test_a_copy_before_the_estimate_is_read_reads_the_same() -> None:
    graph = PoseGraph(np.zeros(3))
    for temporal, extra in loops(40):
        graph.add_node(temporal, extra)
    twin = graph.copy()
    np.testing.assert_array_equal(twin.poses(), graph.poses())


def _built(n: int = 75) -> PoseGraph:
    graph = PoseGraph(np.zeros(3))
    for temporal, extra in loops(n):
        graph.add_node(temporal, extra)
    return graph


def _per_pair(graph: PoseGraph, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
    """The prior as the per-pair path computed it: gtsam's between and Adjoint, 6x6 joint."""
    pose_i, pose_j = (gtsam.Pose2(*graph.pose(k)) for k in (i, j))
    T_i_j = pose_i.between(pose_j)
    jacobian = np.hstack([-np.asarray(T_i_j.inverse().AdjointMap()), np.eye(3)])
    covariance = jacobian @ graph.joint_covariance(i, j) @ jacobian.T
    return np.array([T_i_j.x(), T_i_j.y(), T_i_j.theta()]), 0.5 * (covariance + covariance.T)


def test_grouped_relatives_are_the_per_pair_ones() -> None:
    graph, alone = _built(), _built()
    new = graph.node_count - 1
    groups = [[(3, new), (17, new), (40, new), (60, new), (3, new)], [(5, 50)]]
    graph.plan_relatives(groups)
    for i, j in [pair for group in groups for pair in group] + [(20, 70)]:
        mean, covariance = graph.relative(i, j)
        reference_mean, reference = _per_pair(alone, i, j)
        np.testing.assert_allclose(mean, reference_mean, rtol=0, atol=1e-12)
        np.testing.assert_allclose(covariance, reference, rtol=1e-9, atol=1e-15)
        assert np.linalg.eigvalsh(covariance).min() > 0
    # one pair asked computes its whole group; a pair of no group is a group of one: its
    # 6x6 joint, the Jacobian arithmetic compiled (gtsam's Pose2 to a few ulps)
    assert set(graph._relatives) == {(3, new), (17, new), (40, new), (60, new), (5, 50), (20, 70)}
    for pair in [(5, 50), (20, 70)]:
        mean, covariance = graph.relative(*pair)
        reference_mean, reference = _per_pair(alone, *pair)
        np.testing.assert_allclose(mean, reference_mean, rtol=0, atol=1e-14)
        np.testing.assert_allclose(covariance, reference, rtol=0, atol=1e-14 * abs(reference).max())
    with pytest.raises(ValueError, match="shares its newer node"):
        graph.plan_relatives([[(3, new), (5, 50)]])


def test_a_pairs_prior_depends_on_its_group_not_on_what_was_asked_before() -> None:
    """Graphs in one state given the same groups give the same floats, whichever pairs
    each asks and in which order (a graph shared by particles asks more than a copy)."""
    graph = _built()
    new = graph.node_count - 1
    groups = [[(k, new) for k in range(0, 40, 3)], [(k, new) for k in range(40, 66, 5)]]
    shared, copied = graph.copy(), graph.copy()
    shared.plan_relatives(groups)
    copied.plan_relatives(groups)
    for pair in [(60, new), (3, new), (45, new)]:
        shared.relative(*pair)
    for pair in [(45, new), (9, new), (3, new), (60, new)]:
        for answer, other in zip(copied.relative(*pair), shared.relative(*pair)):
            np.testing.assert_array_equal(answer, other)
    apart = graph.copy()
    apart.plan_relatives([[(3, new), (45, new)]])  # another grouping: close, not the bits
    np.testing.assert_allclose(apart.relative(3, new)[1], copied.relative(3, new)[1], rtol=1e-9)


def test_a_kept_plan_adds_groups_and_keeps_what_was_computed() -> None:
    graph, alone = _built(50), _built(50)
    new = graph.node_count - 1
    graph.plan_relatives([[(10, new), (30, new)]])
    first = graph.relative(10, new)
    twin = graph.copy()
    graph.plan_relatives([[(5, new), (20, new)]], keep=True)
    assert set(graph._relatives) == {(10, new), (30, new)}  # kept, not recomputed
    np.testing.assert_array_equal(graph.relative(10, new)[1], first[1])
    graph.relative(20, new)
    assert set(graph._relatives) == {(10, new), (30, new), (5, new), (20, new)}
    np.testing.assert_allclose(graph.relative(5, new)[1], _per_pair(alone, 5, new)[1], rtol=1e-9)
    with pytest.raises(ValueError, match="kept: new pairs"):
        graph.plan_relatives([[(30, new)]], keep=True)
    assert not twin.planned(5, new) and twin.planned(30, new)  # a copy's plan is its own


def test_a_plan_and_its_priors_last_until_the_next_update() -> None:
    graph = _built(50)
    new = graph.node_count - 1
    graph.plan_relatives([[(10, new), (30, new)]])
    before = graph.relative(10, new)
    twin = graph.copy()
    assert set(twin._relatives) == {(10, new), (30, new)}
    graph.add_constraints([Constraint(10, new, before[0], CLOSE_COV)])  # agrees: poses stay
    assert graph._relatives == {} and graph._planned == {}
    assert np.trace(graph.relative(10, new)[1]) < np.trace(before[1])
    assert set(graph._relatives) == {(10, new)}
    np.testing.assert_array_equal(twin.relative(10, new)[1], before[1])  # copies stay apart


def test_graphs_built_alike_have_one_state_key_and_twins_share_one_plan() -> None:
    graph, again = _built(40), _built(40)
    copy, moved = graph.copy(), graph.copy()
    assert graph.state_key == again.state_key == copy.state_key
    moved.add_constraints([Constraint(3, 39, np.array([0.1, 0.0, 0.0]), CLOSE_COV)])
    assert moved.state_key != graph.state_key and _built(41).state_key != graph.state_key
    graph.plan_relatives([[(3, 39), (20, 39)]], [again, copy])
    graph.relative(20, 39)  # fills the group for all three
    assert set(again._relatives) == set(copy._relatives) == {(3, 39), (20, 39)}
    for twin in (again, copy):
        for answer, reference in zip(twin.relative(3, 39), graph.relative(3, 39)):
            np.testing.assert_array_equal(answer, reference)
    again.add_constraints([Constraint(3, 39, np.array([0.1, 0.0, 0.0]), CLOSE_COV)])
    assert again._relatives == {} and set(graph._relatives) == {(3, 39), (20, 39)}
    assert again.state_key == moved.state_key
    with pytest.raises(ValueError, match="same state"):
        graph.plan_relatives([], [moved])


def test_a_twin_adopts_the_marginals_it_would_have_computed() -> None:
    graph, asked, adopting = _built(40), _built(40), _built(40)
    for g in (graph, asked):
        g.marginal_covariances(refresh_every=3)
    adopting.adopt_marginals(graph)
    for temporal, extra in loops(46)[39:]:  # a loop closure, then refreshes 3 nodes later
        for g in (graph, asked, adopting):
            g.add_node(temporal, extra)
        np.testing.assert_array_equal(graph.marginal_covariances(3), asked.marginal_covariances(3))
        adopting.adopt_marginals(graph)
        np.testing.assert_array_equal(
            adopting.marginal_covariances(3), asked.marginal_covariances(3)
        )
    with pytest.raises(ValueError, match="same state"):
        _built(41).adopt_marginals(graph)

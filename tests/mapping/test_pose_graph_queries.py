"""The pose graph's cheaper queries: estimates read only when needed, and relative priors
for several pairs from one joint covariance."""

from __future__ import annotations

import math

import gtsam
import numpy as np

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


def test_prefetched_relatives_are_the_per_pair_ones() -> None:
    graph, alone = _built(), _built()
    new = graph.node_count - 1
    pairs = [(3, new), (17, new), (40, new), (60, new), (3, new), (5, 50)]
    graph.prefetch_relatives(pairs)
    for i, j in pairs:
        mean, covariance = graph.relative(i, j)
        mean_alone, covariance_alone = alone.relative(i, j)
        np.testing.assert_array_equal(mean, mean_alone)
        np.testing.assert_allclose(covariance, covariance_alone, rtol=1e-9, atol=1e-15)
        assert np.linalg.eigvalsh(covariance).min() > 0
    # a j with a single pair is the per-pair query itself, to the bit
    np.testing.assert_array_equal(graph.relative(5, 50)[1], alone.relative(5, 50)[1])
    assert set(graph._relatives) == set(pairs)


def test_prefetch_keeps_what_is_cached_and_forgets_at_the_next_update() -> None:
    graph = _built(50)
    new = graph.node_count - 1
    before = graph.relative(10, new)
    graph.prefetch_relatives([(10, new), (30, new)])
    np.testing.assert_array_equal(graph.relative(10, new)[1], before[1])  # not recomputed
    graph.add_constraints([Constraint(10, new, before[0], CLOSE_COV)])  # agrees: poses stay
    assert graph._relatives == {}
    assert np.trace(graph.relative(10, new)[1]) < np.trace(before[1])

"""A group's relative priors (``relative_priors``): the compiled pass computes the numpy
formulas it replaced to a few ulps, reads only the blocks it needs, and on a real graph
gives gtsam's per-pair priors to rounding."""

from __future__ import annotations

import math

import gtsam
import numpy as np

from core.mapping.pose_graph import PoseGraph
from core.mapping.relative_priors import group_priors
from tests.mapping.test_pose_graph_queries import loops


def _numpy_priors(
    T_world_i: np.ndarray, T_world_j: np.ndarray, joint: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The vectorised numpy version group_priors replaced (commit 69de99f), unchanged."""
    k = len(T_world_i)
    c1, s1 = np.cos(T_world_i[:, 2]), np.sin(T_world_i[:, 2])
    c2, s2 = math.cos(T_world_j[2]), math.sin(T_world_j[2])
    c, s = c1 * c2 + s1 * s2, c1 * s2 - s1 * c2
    norm = np.hypot(c, s)
    c, s = c / norm, s / norm
    dx, dy = T_world_j[0] - T_world_i[:, 0], T_world_j[1] - T_world_i[:, 1]
    means = np.empty((k, 3))
    x = means[:, 0] = c1 * dx + s1 * dy
    y = means[:, 1] = c1 * dy - s1 * dx
    means[:, 2] = np.arctan2(s, c)
    H = np.zeros((k, 3, 3))
    H[:, 0, 0], H[:, 0, 1], H[:, 0, 2] = -c, -s, c * y - s * x
    H[:, 1, 0], H[:, 1, 1], H[:, 1, 2] = s, -c, -c * x - s * y
    H[:, 2, 2] = -1.0
    blocks = joint.reshape(k + 1, 3, k + 1, 3)
    own = np.arange(k)
    H_t = H.transpose(0, 2, 1)
    covariance = H @ blocks[own, :, own, :] @ H_t + H @ blocks[:k, :, k, :]
    covariance += blocks[k, :, :k, :].transpose(1, 0, 2) @ H_t + blocks[k, :, k, :]
    return means, 0.5 * (covariance + covariance.transpose(0, 2, 1))


def test_the_compiled_pass_is_the_numpy_formulas_to_a_few_ulps() -> None:
    rng = np.random.default_rng(7)
    for _ in range(300):
        k = int(rng.integers(1, 17))
        T_world_i = np.column_stack([rng.normal(0, 30, (k, 2)), rng.uniform(-np.pi, np.pi, k)])
        T_world_j = np.array([*rng.normal(0, 30, 2), rng.uniform(-np.pi, np.pi)])
        A = rng.normal(size=(3 * k + 3, 3 * k + 3))
        joint = 1e-3 * A @ A.T
        means, covariances = group_priors(T_world_i, T_world_j, joint)
        reference_means, reference = _numpy_priors(T_world_i, T_world_j, joint)
        np.testing.assert_allclose(means, reference_means, rtol=0, atol=4e-15)
        np.testing.assert_allclose(
            covariances, reference, rtol=0, atol=1e-14 * abs(reference).max()
        )
        np.testing.assert_array_equal(covariances, covariances.transpose(0, 2, 1))
        # the older nodes' mutual blocks are never read; a column-major joint reads alike
        blanked = joint.copy().reshape(k + 1, 3, k + 1, 3)
        for a in range(k):
            for b in range(k):
                if a != b:
                    blanked[a, :, b, :] = np.nan
        for other in (blanked.reshape(joint.shape), np.asfortranarray(joint)):
            for answer, expected in zip(
                group_priors(T_world_i, T_world_j, other), (means, covariances)
            ):
                np.testing.assert_array_equal(answer, expected)


def test_on_a_real_graph_a_group_gives_gtsams_per_pair_priors() -> None:
    graph = PoseGraph(np.zeros(3))
    for temporal, extra in loops():
        graph.add_node(temporal, extra)
    new, olds = graph.node_count - 1, [2, 17, 40, 44, 60, 73]
    isam = graph._isam
    joint = np.asarray(isam.jointMarginalCovariance(gtsam.KeyVector([*olds, new])).fullMatrix())
    means, covariances = group_priors(graph.poses()[olds], graph.pose(new), joint)
    for n, i in enumerate(olds):  # gtsam's own Pose2 arithmetic on the pair's 6x6 joint
        pose_i, pose_j = gtsam.Pose2(*graph.pose(i)), gtsam.Pose2(*graph.pose(new))
        T_i_j = pose_i.between(pose_j)
        jacobian = np.hstack([-np.asarray(T_i_j.inverse().AdjointMap()), np.eye(3)])
        pair = np.asarray(isam.jointMarginalCovariance(gtsam.KeyVector([i, new])).fullMatrix())
        reference = jacobian @ pair @ jacobian.T
        np.testing.assert_allclose(means[n], [T_i_j.x(), T_i_j.y(), T_i_j.theta()], atol=1e-12)
        np.testing.assert_allclose(covariances[n], reference, rtol=1e-9, atol=1e-15)

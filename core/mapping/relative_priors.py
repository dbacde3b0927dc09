"""Priors of relative poses T_i_j for a group of older nodes i and one newer node j, from
their joint covariance: the Jacobian arithmetic of ``PoseGraph.relative`` for the whole
group in one vectorised pass (moved here from ``pose_graph``, unchanged)."""

from __future__ import annotations

import math

import numpy as np


def group_priors(
    T_world_i: np.ndarray, T_world_j: np.ndarray, joint: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Means T_i_j (k, 3) and covariances (k, 3, 3) for rows T_world_i (k, 3), one
    T_world_j, and the joint covariance of nodes (i_1..i_k, j) (3k + 3 square), as gtsam's
    Pose2.between and inverse().AdjointMap() give them pair by pair."""
    k = len(T_world_i)
    c1, s1 = np.cos(T_world_i[:, 2]), np.sin(T_world_i[:, 2])
    c2, s2 = math.cos(T_world_j[2]), math.sin(T_world_j[2])
    c, s = c1 * c2 + s1 * s2, c1 * s2 - s1 * c2  # rotation i -> j, normalized as Rot2::atan2
    norm = np.hypot(c, s)
    c, s = c / norm, s / norm
    dx, dy = T_world_j[0] - T_world_i[:, 0], T_world_j[1] - T_world_i[:, 1]
    means = np.empty((k, 3))
    x = means[:, 0] = c1 * dx + s1 * dy
    y = means[:, 1] = c1 * dy - s1 * dx
    means[:, 2] = np.arctan2(s, c)
    # d(T_i_j) = H d(T_i) + d(T_j), H = -Ad(T_j_i), both in the nodes' own tangent spaces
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

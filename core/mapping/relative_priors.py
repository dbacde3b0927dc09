"""Priors of relative poses T_i_j for a group of older nodes i and one newer node j, from
their joint covariance: the Jacobian arithmetic of ``PoseGraph.relative`` for the whole
group in one compiled pass (numba).

A group's prior reads only three blocks of the joint: Sigma_ii, Sigma_ij and Sigma_jj; the
older nodes' mutual blocks are never used. The numpy version this replaces (some forty
array calls, ~26 µs a group of any size) computed the same formulas; here the trigonometry
is libm's (as gtsam's Pose2) and the 3x3 products are summed in index order, so a prior
agrees with it to a few ulps (4.4e-16 in a mean, 6.6e-16 of a covariance's largest entry
on random groups), not to the bit. ~1.5 µs a group of up to three nodes.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from core.mapping.block_kernels import product


def group_priors(
    T_world_i: np.ndarray, T_world_j: np.ndarray, joint: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Means T_i_j (k, 3) and covariances (k, 3, 3) for rows T_world_i (k, 3), one
    T_world_j, and the joint covariance of nodes (i_1..i_k, j) (3k + 3 square), as gtsam's
    Pose2.between and inverse().AdjointMap() give them pair by pair."""
    return priors(
        np.ascontiguousarray(T_world_i, dtype=float),
        np.ascontiguousarray(T_world_j, dtype=float),
        np.asarray(joint, dtype=float),
    )


# an explicit signature: compiled (or loaded from the cache beside this module) at import
@numba.njit(
    "Tuple((float64[:, ::1], float64[:, :, ::1]))(float64[:, ::1], float64[::1], float64[:, :])",
    cache=True,
    nogil=True,
)
def priors(
    T_world_i: np.ndarray, T_world_j: np.ndarray, joint: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``group_priors``'s arithmetic: C = H Sigma_ii Hᵀ + H Sigma_ij + Sigma_ji Hᵀ + Sigma_jj
    per older node i, H = -Ad(T_j_i), both in the nodes' own tangent spaces."""
    k = T_world_i.shape[0]
    c2, s2 = math.cos(T_world_j[2]), math.sin(T_world_j[2])
    means, out = np.empty((k, 3)), np.empty((k, 3, 3))
    H = np.zeros((3, 3))
    H[2, 2] = -1.0
    b = 3 * k  # node j's rows and columns
    for n in range(k):
        c1, s1 = math.cos(T_world_i[n, 2]), math.sin(T_world_i[n, 2])
        c, s = c1 * c2 + s1 * s2, c1 * s2 - s1 * c2  # rotation i -> j, as Rot2::atan2
        norm = math.hypot(c, s)
        c, s = c / norm, s / norm
        dx, dy = T_world_j[0] - T_world_i[n, 0], T_world_j[1] - T_world_i[n, 1]
        x, y = c1 * dx + s1 * dy, c1 * dy - s1 * dx
        means[n, 0], means[n, 1], means[n, 2] = x, y, math.atan2(s, c)
        H[0, 0], H[0, 1], H[0, 2] = -c, -s, c * y - s * x
        H[1, 0], H[1, 1], H[1, 2] = s, -c, -c * x - s * y
        a = 3 * n
        own = product(product(H, joint[a : a + 3, a : a + 3], False), H, True)
        cross = product(H, joint[a : a + 3, b : b + 3], False)
        back = product(joint[b : b + 3, a : a + 3], H, True)
        C = (own + cross) + (back + joint[b : b + 3, b : b + 3])  # the numpy version's order
        for r in range(3):
            for q in range(3):
                out[n, r, q] = 0.5 * (C[r, q] + C[q, r])
    return means, out

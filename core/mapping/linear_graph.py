"""The pose graph's whitened Jacobian at iSAM2's linearization point, built here (numba)
instead of by GTSAM's ``linearize`` and ``sparseJacobian_`` (about 0.55 ms on
campus_large's final graph of 422 factors, as much as the marginal kernel it feeds).

``FactorTable`` keeps what each factor adds to the Jacobian: its nodes, its measurement
and its covariance Σ. ``triplets`` linearizes them as GTSAM 4.3 does: the error
of a ``BetweenFactorPose2`` is Logmap(measured⁻¹ between(x_i, x_j)), whose Jacobians are
``Pose2::LogmapDerivative`` times between's (-Ad(between⁻¹) in x_i, I in x_j); a
``PriorFactorPose2``'s is Logmap(prior⁻¹ x_j); each is whitened by R = L⁻¹, Σ = L Lᵀ
(RᵀR = Σ⁻¹, as GTSAM's noise model whitens). H = AᵀA is GTSAM's to rounding (R is
computed apart, the rotations from the poses' angles): the marginals
agree with the GTSAM-linearized ones to about 1e-11 of an entry, not to the bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from core.mapping.marginal_kernels import chol3, inverse_lower

ANCHOR = -1  # ``i`` of the anchor's unary prior


class FactorTable:
    """Append-only arrays of factors: nodes (i, j), measurement T_i_j (the anchor's: its
    prior pose), covariance (3, 3)."""

    def __init__(self) -> None:
        self.nodes = np.zeros((16, 2), dtype=np.int64)
        self.measured = np.zeros((16, 3))
        self.covariance = np.zeros((16, 3, 3))
        self.count = 0

    def append(self, i: int, j: int, T_i_j: np.ndarray, covariance: np.ndarray) -> None:
        if self.count == len(self.nodes):
            grown = 2 * len(self.nodes)
            self.nodes = np.resize(self.nodes, (grown, 2))
            self.measured = np.resize(self.measured, (grown, 3))
            self.covariance = np.resize(self.covariance, (grown, 3, 3))
        k = self.count
        self.nodes[k] = i, j
        self.measured[k] = T_i_j
        self.covariance[k] = covariance
        self.count += 1

    def copy(self) -> FactorTable:
        twin = FactorTable.__new__(FactorTable)
        twin.nodes, twin.measured = self.nodes.copy(), self.measured.copy()
        twin.covariance, twin.count = self.covariance.copy(), self.count
        return twin

    def triplets(
        self, linearization_point: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """0-based (rows, cols, values) of the whitened Jacobian A at the poses (n, 3),
        sorted by row: the marginal kernel's input (``marginal_kernels.marginals``)."""
        k = self.count
        return whitened_jacobian(
            np.ascontiguousarray(linearization_point, dtype=np.float64),
            self.nodes[:k],
            self.measured[:k],
            self.covariance[:k],
        )


@numba.njit(cache=True, nogil=True)
def _log_derivative(
    measured: np.ndarray, c: float, s: float, tx: float, ty: float, out: np.ndarray
) -> None:
    """``Pose2::LogmapDerivative`` of d = measured⁻¹ h, h given as rotation (c, s) and
    translation (tx, ty): the Jacobian of the factor's error Logmap(d) in h."""
    cm, sm = math.cos(measured[2]), math.sin(measured[2])
    cd, sd = cm * c + sm * s, cm * s - sm * c  # d = measured.between(h)
    ex, ey = tx - measured[0], ty - measured[1]
    dx, dy = cm * ex + sm * ey, -sm * ex + cm * ey
    w = math.atan2(sd, cd)
    if abs(w) < 1e-10:  # Pose2::Logmap
        v1, v2 = dx, dy
    else:
        c_1 = cd - 1.0
        det = c_1 * c_1 + sd * sd
        ux, uy = cd * dx + sd * dy - dx, -sd * dx + cd * dy - dy  # R.unrotate(t) - t
        v1, v2 = (w / det) * -uy, (w / det) * ux  # rotated by pi/2
    out[:] = 0.0
    out[2, 2] = 1.0
    if abs(w) > 1e-5:
        half_cot = 0.5 * math.sin(w) / (1.0 - math.cos(w))
        out[0, 0], out[0, 1] = w * half_cot, -0.5 * w
        out[0, 2] = v1 / w - v1 * half_cot + 0.5 * v2
        out[1, 0], out[1, 1] = 0.5 * w, w * half_cot
        out[1, 2] = v2 / w - 0.5 * v1 - v2 * half_cot
    else:
        out[0, 0], out[0, 2] = 1.0, 0.5 * v2
        out[1, 1], out[1, 2] = 1.0, -0.5 * v1


@numba.njit(cache=True, nogil=True, inline="always")
def _product_into(out: np.ndarray, a: np.ndarray, b: np.ndarray) -> None:
    """out = a @ b for 3x3 blocks, each entry summed in index order from 0.0."""
    for r in range(3):
        for q in range(3):
            t = 0.0
            for k in range(3):
                t += a[r, k] * b[k, q]
            out[r, q] = t


# an explicit signature: compiled (or loaded from the cache beside this module) at import
@numba.njit(
    "Tuple((int64[::1], int64[::1], float64[::1]))"
    "(float64[:, ::1], int64[:, :], float64[:, :], float64[:, :, :])",
    cache=True,
    nogil=True,
)
def whitened_jacobian(
    poses: np.ndarray, nodes: np.ndarray, measured: np.ndarray, covariance: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, cols, values) of A: three rows a factor, in factor order; a between factor's
    row has node i's three columns then node j's, the anchor's node j's three."""
    m = nodes.shape[0]
    rows = np.empty(18 * m, dtype=np.int64)
    cols = np.empty(18 * m, dtype=np.int64)
    values = np.empty(18 * m)
    H = np.zeros((3, 3))  # Pose2::between's Jacobian in x_i
    H[2, 2] = -1.0
    local = np.zeros((3, 3))  # the error's Jacobian in h(x): Logmap's at measured⁻¹ h(x)
    A_i, A_j = np.zeros((3, 3)), np.zeros((3, 3))
    e = 0
    for f in range(m):
        i, j = nodes[f, 0], nodes[f, 1]
        c2, s2 = math.cos(poses[j, 2]), math.sin(poses[j, 2])
        if i == ANCHOR:  # h(x) = x_j
            c, s, tx, ty = c2, s2, poses[j, 0], poses[j, 1]
        else:  # h(x) = between(x_i, x_j)
            c1, s1 = math.cos(poses[i, 2]), math.sin(poses[i, 2])
            c, s = c1 * c2 + s1 * s2, -s1 * c2 + c1 * s2
            x, y = poses[j, 0] - poses[i, 0], poses[j, 1] - poses[i, 1]
            tx, ty = c1 * x + s1 * y, -s1 * x + c1 * y
            H[0, 0], H[0, 1], H[0, 2] = -c, -s, -s2 * x + c2 * y
            H[1, 0], H[1, 1], H[1, 2] = s, -c, -c2 * x - s2 * y
        _log_derivative(measured[f], c, s, tx, ty, local)
        R = inverse_lower(chol3(covariance[f]))  # the whitening
        _product_into(A_j, R, local)
        if i != ANCHOR:
            _product_into(A_i, A_j, H)
        for r in range(3):
            row = 3 * f + r
            if i != ANCHOR:
                for q in range(3):
                    rows[e], cols[e], values[e] = row, 3 * i + q, A_i[r, q]
                    e += 1
            for q in range(3):
                rows[e], cols[e], values[e] = row, 3 * j + q, A_j[r, q]
                e += 1
    return rows[:e].copy(), cols[:e].copy(), values[:e].copy()

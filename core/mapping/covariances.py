"""Covariances of planar poses: frames, the odometry model, and chains of steps.

GTSAM's convention throughout: a pose's covariance lives in its tangent space, the right
perturbation T * Exp(xi) with xi = (x, y, theta) and the translation in the pose's own
frame. Matcher covariances are in the reference frame's axes; ``to_reference`` and
``to_tangent`` convert between the two at a pose with heading theta.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from core.config import OdometryModel
from core.mapping.gaussian_kernels import rotated_covariance
from core.se2 import PoseLike, as_pose, inverse, wrap_angle
from core.se2_kernels import fma, inverse_xy

# an explicit signature: compiled (or loaded from the cache beside this module) at import;
# a read-only array type takes writable covariances too (the matcher hands out read-only ones)
_MATRIX = types.Array(types.float64, 2, "A", readonly=True)
_MOVED = types.float64[:, ::1](_MATRIX, *(types.float64,) * 4, _MATRIX)


def to_reference(covariance: np.ndarray, theta: float) -> np.ndarray:
    """Tangent-space covariance at a pose with heading theta -> reference-frame covariance:
    ``J @ covariance @ J.T``, J = [[c, -s, 0], [s, c, 0], [0, 0, 1]] (compiled, the same
    floats: ``core.mapping.gaussian_kernels``)."""
    return rotated_covariance(np.asarray(covariance, dtype=np.float64), float(theta))


def to_tangent(covariance: np.ndarray, theta: float) -> np.ndarray:
    """Inverse of ``to_reference``."""
    return to_reference(covariance, -theta)


def odometry_covariance(T_step: np.ndarray, model: OdometryModel) -> np.ndarray:
    """Covariance of a dead-reckoned step (tangent space), growing with distance and turn."""
    distance, turn = float(np.hypot(T_step[0], T_step[1])), abs(float(T_step[2]))
    trans = model.trans_var_per_m * distance + model.floor_var
    rot = model.rot_var_per_m * distance + model.rot_var_per_rad * turn + model.floor_var / 10
    return np.diag([trans, trans, rot])


def adjoint(T: PoseLike) -> np.ndarray:
    """SE(2) adjoint (3, 3): Exp(xi) * T = T * Exp(adjoint(T^-1) @ xi)."""
    x, y, theta = as_pose(T)
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, y], [s, c, -x], [0.0, 0.0, 1.0]])


def chained(covariance_ab: np.ndarray, T_b_c: PoseLike, covariance_bc: np.ndarray) -> np.ndarray:
    """Tangent covariance of T_a_c = T_a_b * T_b_c from independent tangent covariances:
    ``M @ covariance_ab @ M.T + covariance_bc``, M = adjoint(inverse(T_b_c)). The front end
    chains every matched scan; one compiled pass (``_moved``) instead of a dozen numpy calls
    on 3x3 arrays, the same floats."""
    x, y, theta = as_pose(T_b_c).tolist()
    ix, iy = inverse_xy(x, y, theta)
    ab = np.asarray(covariance_ab, dtype=np.float64)
    bc = np.asarray(covariance_bc, dtype=np.float64)
    if not (ab.shape == bc.shape == (3, 3) and math.isfinite(ix) and math.isfinite(iy)):
        moved = adjoint(inverse(T_b_c))  # numpy's path: it raises or broadcasts as before
        return moved @ covariance_ab @ moved.T + covariance_bc
    back = wrap_angle(wrap_angle(-theta))  # inverse's angle, wrapped again by adjoint's read
    return _moved(ab, ix, iy, math.cos(back), math.sin(back), bc)


@numba.njit(_MOVED, cache=True, nogil=True)
def _moved(ab: np.ndarray, x: float, y: float, c: float, s: float, bc: np.ndarray) -> np.ndarray:
    """``M @ ab @ M.T + bc`` for M = [[c, -s, y], [s, c, -x], [0, 0, 1]]: each product entry
    a chain of fused multiply-adds from 0.0 over k = 0, 1, 2, as OpenBLAS's 3x3 gemm rounds
    it (``gaussian_kernels``), then numpy's add."""
    moved = np.array([[c, -s, y], [s, c, -x], [0.0, 0.0, 1.0]])
    left = np.empty((3, 3))
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc = fma(moved[i, k], ab[k, j], acc)
            left[i, j] = acc
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc = fma(left[i, k], moved[j, k], acc)
            out[i, j] = acc + bc[i, j]
    return out

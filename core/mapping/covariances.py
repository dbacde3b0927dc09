"""Covariances of planar poses: frames, the odometry model, and chains of steps.

GTSAM's convention throughout: a pose's covariance lives in its tangent space, the right
perturbation T * Exp(xi) with xi = (x, y, theta) and the translation in the pose's own
frame. Matcher covariances are in the reference frame's axes; ``to_reference`` and
``to_tangent`` convert between the two at a pose with heading theta.
"""

from __future__ import annotations

import math

import numpy as np

from core.config import OdometryModel
from core.mapping.gaussian_kernels import rotated_covariance
from core.se2 import PoseLike, as_pose, inverse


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
    """Tangent covariance of T_a_c = T_a_b * T_b_c from independent tangent covariances."""
    moved = adjoint(inverse(T_b_c))
    return moved @ covariance_ab @ moved.T + covariance_bc

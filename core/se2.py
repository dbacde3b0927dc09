"""Planar rigid transforms (SE2) as ``(x, y, theta)`` numpy arrays.

``T_a_b`` is the pose of frame b in frame a: it maps points from b into a, so
``compose(T_a_b, T_b_c) == T_a_c`` and ``between(T_w_a, T_w_b) == T_a_b``. Angles are
radians, counter-clockwise, wrapped to [-pi, pi); lengths are metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypeGuard, overload

import numpy as np

from core.se2_kernels import compose_xy, inverse_xy, transform_xy
from core.se2_poses import between_pose, compose_pose

PoseLike = Sequence[float] | np.ndarray
_TWO_PI = 2.0 * math.pi
_FLOAT64 = np.dtype(np.float64)


def as_pose(pose: PoseLike) -> np.ndarray:
    """A float64 copy of ``(x, y, theta)``, shape (3,), theta wrapped."""
    return np.array([*_parts(pose)])


def _parts(pose: PoseLike) -> tuple[float, float, float]:
    """``as_pose(pose)`` as three Python floats, without building the array: a float64
    array of shape (3,) (what the engine passes) is read directly."""
    if _pose_array(pose):
        x, y, theta = pose.tolist()
    else:
        array = np.asarray(pose, dtype=np.float64).reshape(-1)
        x, y, theta = array.tolist() if array.shape == (3,) else (math.nan,) * 3
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
        raise ValueError(f"a pose is three finite numbers (x, y, theta), got {pose!r}")
    return x, y, wrap_angle(theta)


@overload
def wrap_angle(theta_rad: float) -> float: ...


@overload
def wrap_angle(theta_rad: np.ndarray) -> np.ndarray: ...


def wrap_angle(theta_rad: float | np.ndarray) -> float | np.ndarray:
    """Angle(s) wrapped to [-pi, pi): a float for a scalar, an array of the same shape for
    an array. The one wrap of the project: the range is half-open, so -pi stays -pi and an
    angle a hair below -pi (which ``(a + pi) % 2pi - pi`` alone rounds to +pi) becomes -pi.
    """
    if isinstance(theta_rad, (float, int)):  # scalars without numpy's per-call overhead:
        scalar = (float(theta_rad) + math.pi) % _TWO_PI - math.pi  # the same float64 ops
        return scalar - _TWO_PI if scalar >= math.pi else scalar
    wrapped = (np.asarray(theta_rad, dtype=np.float64) + np.pi) % (2.0 * np.pi) - np.pi
    wrapped = np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)  # float rounding
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def rotation(theta_rad: float) -> np.ndarray:
    """The 2x2 rotation matrix of an angle."""
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    return np.array([[c, -s], [s, c]])


# compose, inverse and between are the numpy expressions in their docstrings, the same floats
# (``core.se2_kernels``: the rotations' fused multiply-adds), on Python floats: the engine
# calls them hundreds of times per node, where numpy's arrays cost more than the arithmetic


def _pose_array(pose: PoseLike) -> TypeGuard[np.ndarray]:
    """A float64 array of shape (3,), what the engine passes: read directly."""
    return type(pose) is np.ndarray and pose.dtype is _FLOAT64 and pose.shape == (3,)


def compose(T_a_b: PoseLike, T_b_c: PoseLike) -> np.ndarray:
    """T_a_c = T_a_b * T_b_c: ``a_b[:2] + rotation(a_b[2]) @ b_c[:2]``, angles summed and
    wrapped."""
    if _pose_array(T_a_b) and _pose_array(T_b_c):  # one compiled call (``core.se2_poses``)
        x, y, theta, finite = compose_pose(*T_a_b.tolist(), *T_b_c.tolist())
        if finite:
            return np.array([x, y, theta])
    ax, ay, a_theta = _parts(T_a_b)
    bx, by, b_theta = _parts(T_b_c)
    x, y = compose_xy(ax, ay, a_theta, bx, by)
    return np.array([x, y, wrap_angle(a_theta + b_theta)])


def inverse(T_a_b: PoseLike) -> np.ndarray:
    """T_b_a, the inverse transform: ``-(rotation(a_b[2]).T @ a_b[:2])``, angle negated."""
    x, y, theta = _parts(T_a_b)
    return np.array([*inverse_xy(x, y, theta), wrap_angle(-theta)])


def between(T_w_a: PoseLike, T_w_b: PoseLike) -> np.ndarray:
    """T_a_b: the pose of b seen from a, given both in a common frame w;
    ``compose(inverse(T_w_a), T_w_b)``."""
    if _pose_array(T_w_a) and _pose_array(T_w_b):  # one compiled call (``core.se2_poses``)
        x, y, theta, finite = between_pose(*T_w_a.tolist(), *T_w_b.tolist())
        if finite:
            return np.array([x, y, theta])
    ax, ay, a_theta = _parts(T_w_a)
    bx, by, b_theta = _parts(T_w_b)
    ix, iy = inverse_xy(ax, ay, a_theta)
    i_theta = wrap_angle(wrap_angle(-a_theta))  # compose wraps inverse's wrapped angle again
    x, y = compose_xy(ix, iy, i_theta, bx, by)
    return np.array([x, y, wrap_angle(i_theta + b_theta)])


def transform_points(points_b: np.ndarray, T_a_b: PoseLike) -> np.ndarray:
    """Points (n, 2) in frame b mapped into frame a, shape (n, 2)."""
    x, y, theta = _parts(T_a_b)
    points = np.asarray(points_b, dtype=np.float64).reshape(-1, 2)
    if points.flags.c_contiguous:  # one compiled pass, numpy's floats (``se2_kernels``)
        return transform_xy(points, x, y, float(np.cos(theta)), float(np.sin(theta)))
    return points @ rotation(theta).T + np.array([x, y])

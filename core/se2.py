"""Planar rigid transforms (SE2) as ``(x, y, theta)`` numpy arrays.

``T_a_b`` is the pose of frame b in frame a: it maps points from b into a, so
``compose(T_a_b, T_b_c) == T_a_c`` and ``between(T_w_a, T_w_b) == T_a_b``. Angles are
radians, counter-clockwise, wrapped to [-pi, pi); lengths are metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import overload

import numpy as np

PoseLike = Sequence[float] | np.ndarray
_TWO_PI = 2.0 * math.pi


def as_pose(pose: PoseLike) -> np.ndarray:
    """A float64 copy of ``(x, y, theta)``, shape (3,), theta wrapped."""
    array = np.asarray(pose, dtype=np.float64).reshape(-1)
    x, y, theta = array.tolist() if array.shape == (3,) else (math.nan,) * 3
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
        raise ValueError(f"a pose is three finite numbers (x, y, theta), got {pose!r}")
    return np.array([x, y, wrap_angle(theta)])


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


def compose(T_a_b: PoseLike, T_b_c: PoseLike) -> np.ndarray:
    """T_a_c = T_a_b * T_b_c."""
    a_b, b_c = as_pose(T_a_b), as_pose(T_b_c)
    xy = a_b[:2] + rotation(a_b[2]) @ b_c[:2]
    return np.array([xy[0], xy[1], wrap_angle(a_b[2] + b_c[2])])


def inverse(T_a_b: PoseLike) -> np.ndarray:
    """T_b_a, the inverse transform."""
    a_b = as_pose(T_a_b)
    xy = -(rotation(a_b[2]).T @ a_b[:2])
    return np.array([xy[0], xy[1], wrap_angle(-a_b[2])])


def between(T_w_a: PoseLike, T_w_b: PoseLike) -> np.ndarray:
    """T_a_b: the pose of b seen from a, given both in a common frame w."""
    return compose(inverse(T_w_a), T_w_b)


def transform_points(points_b: np.ndarray, T_a_b: PoseLike) -> np.ndarray:
    """Points (n, 2) in frame b mapped into frame a, shape (n, 2)."""
    a_b = as_pose(T_a_b)
    points = np.asarray(points_b, dtype=np.float64).reshape(-1, 2)
    return points @ rotation(a_b[2]).T + a_b[:2]

"""Wheel odometry with realistic drift, integrated from the true motion.

Each step of true motion between two samples is split into a translation ``dtrans`` (m,
the chord length) and a rotation ``drot`` (rad). The odometry measures

    dtrans' = (1 + scale_bias) * dtrans + n_t,       n_t ~ N(0, a^2 |dtrans|)
    drot'   = drot + rot_bias_per_m * dtrans + n_r,  n_r ~ N(0, b^2 |dtrans| + c^2 |drot|)

with a = trans_noise_per_sqrt_m, b = rot_noise_per_sqrt_m, c = rot_noise_per_sqrt_rad:
a random walk whose variance grows linearly with distance and turn (so its standard
deviation grows like their square roots), plus a deterministic scale error and a heading
drift per metre. Increments are integrated along the chord at the mid-step heading, which
is exact for constant-curvature steps, into a pose in the odometry frame that starts at
(0, 0, 0). Everything is vectorized; the same generator state gives the same bits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.se2 import wrap_angle
from core.tours.recipes import OdometrySpec


@dataclass(frozen=True)
class MotionIncrements:
    """Per-step motion: chord length ``dtrans_m`` (>= 0) and heading change ``drot_rad``."""

    dtrans_m: np.ndarray
    drot_rad: np.ndarray


def true_increments(T_world_base: np.ndarray) -> MotionIncrements:
    """Motion between consecutive true poses (N, 3: x, y, theta) -> N-1 increments."""
    step = np.diff(T_world_base[:, :2], axis=0)
    return MotionIncrements(
        dtrans_m=np.hypot(step[:, 0], step[:, 1]), drot_rad=wrap_angle(np.diff(T_world_base[:, 2]))
    )


def measured_increments(
    true: MotionIncrements, spec: OdometrySpec, rng: np.random.Generator
) -> MotionIncrements:
    """What the odometry measures for the true increments: biased and noisy."""
    dtrans, drot = true.dtrans_m, true.drot_rad
    n_trans = rng.standard_normal(dtrans.shape)
    n_rot = rng.standard_normal(dtrans.shape)
    trans_std = spec.trans_noise_per_sqrt_m * np.sqrt(dtrans)
    rot_std = np.sqrt(
        spec.rot_noise_per_sqrt_m**2 * dtrans + spec.rot_noise_per_sqrt_rad**2 * np.abs(drot)
    )
    return MotionIncrements(
        dtrans_m=(1.0 + spec.scale_bias) * dtrans + trans_std * n_trans,
        drot_rad=drot + spec.rot_bias_per_m * dtrans + rot_std * n_rot,
    )


def integrate(increments: MotionIncrements) -> np.ndarray:
    """Cumulative poses (N+1, 3) in the odometry frame, starting at (0, 0, 0).

    The odometry frame is the start pose itself, so heading is the summed rotation and
    each chord lies at the mid-step heading (the robot moves along its heading).
    """
    theta = np.concatenate([[0.0], np.cumsum(increments.drot_rad)])
    mid = theta[:-1] + 0.5 * increments.drot_rad
    x = np.concatenate([[0.0], np.cumsum(increments.dtrans_m * np.cos(mid))])
    y = np.concatenate([[0.0], np.cumsum(increments.dtrans_m * np.sin(mid))])
    return np.stack([x, y, wrap_angle(theta)], axis=1)


def drifting_odometry(
    T_world_base: np.ndarray, spec: OdometrySpec, rng: np.random.Generator
) -> np.ndarray:
    """Dead-reckoned poses T_odom_base (N, 3) for true poses T_world_base (N, 3)."""
    return integrate(measured_increments(true_increments(T_world_base), spec, rng))


def align_to_start(T_odom_base: np.ndarray, T_world_start: np.ndarray) -> np.ndarray:
    """Odometry poses (N, 3) expressed in the world frame, anchored at the true start."""
    x0, y0, theta0 = T_world_start
    x, y, theta = T_odom_base[:, 0], T_odom_base[:, 1], T_odom_base[:, 2]
    c, s = np.cos(theta0), np.sin(theta0)
    return np.stack([x0 + c * x - s * y, y0 + s * x + c * y, wrap_angle(theta + theta0)], axis=1)

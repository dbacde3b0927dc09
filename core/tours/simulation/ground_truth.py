"""Ground truth of a simulated tour: how far dead reckoning has drifted, and a summary.

Drift compares the odometry pose, carried into the world frame by anchoring the odometry
frame at the true start pose (T_world_odom = T_world_base(t0) * T_odom_base(t0)^-1), with
the true pose at the same time. Works on any message list with ``odometry`` and
``true_pose`` messages, simulated or not.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from core.errors import SemanticMapsError
from core.se2 import wrap_angle
from core.tours.format import Message, OdometryMessage, TruePoseMessage
from core.tours.simulation.route import interpolate_poses


@dataclass(frozen=True)
class DriftSample:
    """Dead-reckoning error at time ``t_s``: position (m) and absolute heading (deg)."""

    t_s: float
    position_error_m: float
    heading_error_deg: float


@dataclass(frozen=True)
class SimulationReport:
    """What a simulated tour contains and how far its odometry drifted by the end."""

    duration_s: float
    path_length_m: float
    scan_count: int
    odometry_count: int
    utterance_count: int
    final_drift: DriftSample


_POSE_MESSAGES: dict[str, type[OdometryMessage] | type[TruePoseMessage]] = {
    "odometry": OdometryMessage,
    "true_pose": TruePoseMessage,
}


def _pose_track(messages: Iterable[Message], kind: str) -> tuple[np.ndarray, np.ndarray]:
    message_type = _POSE_MESSAGES[kind]
    rows = [(m.t, m.x, m.y, m.theta) for m in messages if isinstance(m, message_type)]
    if len(rows) < 1:
        raise SemanticMapsError(f"no {kind} messages to compare")
    track = np.array(rows, dtype=float)
    return track[:, 0], track[:, 1:]


def _compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b for one pose ``a`` (3,) and poses ``b`` (N, 3)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.stack(
        [
            a[0] + c * b[:, 0] - s * b[:, 1],
            a[1] + s * b[:, 0] + c * b[:, 1],
            wrap_angle(a[2] + b[:, 2]),
        ],
        axis=1,
    )


def _inverse(p: np.ndarray) -> np.ndarray:
    c, s = math.cos(p[2]), math.sin(p[2])
    return np.array([-c * p[0] - s * p[1], s * p[0] - c * p[1], -p[2]])


def dead_reckoning_error(messages: list[Message], at_times_s: Iterable[float]) -> list[DriftSample]:
    """Drift of the odometry against the true pose at each time (seconds).

    Both tracks are interpolated linearly; times outside a track take its end pose.
    """
    odom_t, odom = _pose_track(messages, "odometry")
    true_t, true = _pose_track(messages, "true_pose")
    t0 = max(odom_t[0], true_t[0])
    T_world_odom = _compose(
        interpolate_poses(np.array([t0]), true_t, true)[0],
        _inverse(interpolate_poses(np.array([t0]), odom_t, odom)[0])[None],
    )[0]
    times = np.asarray(list(at_times_s), dtype=float)
    estimated = _compose(T_world_odom, interpolate_poses(times, odom_t, odom))
    truth = interpolate_poses(times, true_t, true)
    position = np.hypot(*(estimated[:, :2] - truth[:, :2]).T)
    heading = np.degrees(np.abs(wrap_angle(estimated[:, 2] - truth[:, 2])))
    return [DriftSample(float(t), float(p), float(h)) for t, p, h in zip(times, position, heading)]


def simulation_report(messages: list[Message]) -> SimulationReport:
    """Counts, duration, true path length and the drift at the last true pose."""
    true_t, true = _pose_track(messages, "true_pose")
    counts = {
        kind: sum(1 for m in messages if m.type == kind)
        for kind in ("scan", "odometry", "utterance")
    }
    return SimulationReport(
        duration_s=float(messages[-1].t - messages[0].t) if messages else 0.0,
        path_length_m=float(np.sum(np.hypot(*np.diff(true[:, :2], axis=0).T))),
        scan_count=counts["scan"],
        odometry_count=counts["odometry"],
        utterance_count=counts["utterance"],
        final_drift=dead_reckoning_error(messages, [true_t[-1]])[0],
    )

"""Revisit detection on a known path, and the drift measured between the visits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.tours.revisits import Trajectory, find_revisits


def square_laps(laps: int, side_m: float = 10.0, step_m: float = 0.5) -> np.ndarray:
    """True poses walking a square counter-clockwise, shape (n, 3)."""
    poses = []
    for k in range(int(laps * 4 * side_m / step_m) + 1):
        s = k * step_m
        leg, along = divmod(s % (4 * side_m), side_m)
        corners = [(0, 0), (side_m, 0), (side_m, side_m), (0, side_m)]
        (x0, y0), (x1, y1) = corners[int(leg)], corners[(int(leg) + 1) % 4]
        poses.append(
            (
                x0 + (x1 - x0) * along / side_m,
                y0 + (y1 - y0) * along / side_m,
                math.pi / 2 * int(leg),
            )
        )
    return np.array(poses)


def dead_reckon(true_poses: np.ndarray, heading_bias_per_m: float) -> np.ndarray:
    """Integrate the true increments with an extra rotation per metre travelled."""
    odom = [np.zeros(3)]
    heading_error = 0.0
    for a, b in zip(true_poses[:-1], true_poses[1:]):
        step = np.hypot(*(b[:2] - a[:2]))
        heading_error += heading_bias_per_m * step
        direction = math.atan2(b[1] - a[1], b[0] - a[0]) + heading_error
        last = odom[-1]
        odom.append(
            np.array(
                [
                    last[0] + step * math.cos(direction),
                    last[1] + step * math.sin(direction),
                    b[2] + heading_error,
                ]
            )
        )
    return np.array(odom)


def test_perfect_odometry_revisit_has_no_error() -> None:
    truth = square_laps(2)
    revisits = find_revisits(Trajectory(np.arange(len(truth)), truth, truth.copy()))
    # the second lap revisits all the way: its start (1.5 m from the start, 38.5 m
    # travelled), then every 25 m, then its end
    assert [(r.earlier_scan, r.later_scan) for r in revisits] == [(0, 77), (47, 127), (0, 160)]
    revisit = revisits[0]
    assert revisit.travelled_m == pytest.approx(38.5)
    assert revisit.relative_error_m == pytest.approx(0.0, abs=1e-9)
    assert revisit.relative_error_deg == pytest.approx(0.0, abs=1e-9)


def test_heading_bias_shows_as_drift_between_visits() -> None:
    truth = square_laps(2)
    odom = dead_reckon(truth, heading_bias_per_m=0.005)
    revisit = find_revisits(Trajectory(np.arange(len(truth)), truth, odom), every_m=1e3)[0]
    assert (revisit.earlier_scan, revisit.later_scan) == (0, 77)
    assert revisit.relative_error_deg == pytest.approx(math.degrees(0.005 * 38.5), rel=1e-6)
    assert 1.0 < revisit.relative_error_m < 2.0  # 0.2 rad of heading drift over a 40 m lap


def test_no_revisit_on_a_straight_line() -> None:
    truth = np.column_stack([np.arange(0, 100, 0.5), np.zeros(200), np.zeros(200)])
    assert find_revisits(Trajectory(np.arange(200), truth, truth.copy())) == []

"""Odometry drift: exact without error, bias and random-walk statistics over many seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.se2 import wrap_angle
from core.tours.recipes import OdometrySpec
from core.tours.simulation.odometry_drift import align_to_start, drifting_odometry

PERFECT = OdometrySpec(
    trans_noise_per_sqrt_m=0.0,
    rot_noise_per_sqrt_m=0.0,
    rot_noise_per_sqrt_rad=0.0,
    scale_bias=0.0,
    rot_bias_per_m=0.0,
)


def _straight(length_m: float, step_m: float = 0.05) -> np.ndarray:
    s = np.arange(0.0, length_m + 1e-9, step_m)
    return np.stack(
        [1.0 + s * math.cos(0.3), 2.0 + s * math.sin(0.3), np.full(s.shape, 0.3)], axis=1
    )


def _square(side_m: float, step_m: float = 0.05, turn_steps: int = 40) -> np.ndarray:
    """A square loop walked counter-clockwise, turning in place at the corners."""
    poses, x, y, theta = [], 0.0, 0.0, 0.0
    for _ in range(4):
        for _ in range(int(round(side_m / step_m))):
            poses.append((x, y, theta))
            x, y = x + step_m * math.cos(theta), y + step_m * math.sin(theta)
        for k in range(turn_steps):
            poses.append((x, y, theta + k * (math.pi / 2) / turn_steps))
        theta += math.pi / 2
    poses.append((x, y, theta))
    return np.array(poses)


def _end_errors(truth: np.ndarray, spec: OdometrySpec, seeds: range) -> np.ndarray:
    """(seeds, 2): final position error (m) and signed heading error (rad)."""
    rows = []
    for seed in seeds:
        odom = drifting_odometry(truth, spec, np.random.default_rng(seed))
        end = align_to_start(odom, truth[0])[-1]
        rows.append(
            (math.hypot(*(end[:2] - truth[-1, :2])), float(wrap_angle(end[2] - truth[-1, 2])))
        )
    return np.array(rows)


@pytest.mark.parametrize("truth", [_straight(20.0), _square(10.0)])
def test_perfect_odometry_reproduces_the_path(truth: np.ndarray) -> None:
    odom = drifting_odometry(truth, PERFECT, np.random.default_rng(0))
    np.testing.assert_allclose(odom[0], [0.0, 0.0, 0.0])
    world = align_to_start(odom, truth[0])
    np.testing.assert_allclose(world[:, :2], truth[:, :2], atol=1e-9)
    np.testing.assert_allclose(wrap_angle(world[:, 2] - truth[:, 2]), 0.0, atol=1e-9)


def test_scale_bias_stretches_a_straight_line() -> None:
    spec = PERFECT.model_copy(update={"scale_bias": 0.05})
    odom = drifting_odometry(_straight(20.0), spec, np.random.default_rng(0))
    assert math.hypot(*odom[-1, :2]) == pytest.approx(21.0, rel=1e-9)


@pytest.mark.parametrize("truth, distance_m", [(_straight(50.0), 50.0), (_square(25.0), 100.0)])
def test_heading_drift_mean_is_bias_times_distance(truth: np.ndarray, distance_m: float) -> None:
    spec = OdometrySpec(
        rot_bias_per_m=0.003, rot_noise_per_sqrt_m=0.01, rot_noise_per_sqrt_rad=0.02
    )
    heading = _end_errors(truth, spec, range(200))[:, 1]
    turned = 2 * math.pi if distance_m == 100.0 else 0.0
    expected_std = math.sqrt(0.01**2 * distance_m + 0.02**2 * turned)
    standard_error = expected_std / math.sqrt(200)
    assert heading.mean() == pytest.approx(0.003 * distance_m, abs=3 * standard_error)
    assert heading.std() == pytest.approx(expected_std, rel=0.15)


def test_heading_noise_grows_like_sqrt_distance() -> None:
    spec = PERFECT.model_copy(update={"rot_noise_per_sqrt_m": 0.02})
    short = _end_errors(_straight(16.0), spec, range(300))[:, 1].std()
    long = _end_errors(_straight(64.0), spec, range(300))[:, 1].std()
    assert long / short == pytest.approx(2.0, rel=0.15)  # sqrt(64 / 16)
    assert short == pytest.approx(0.02 * 4.0, rel=0.15)


def test_along_track_noise_grows_like_sqrt_distance() -> None:
    spec = PERFECT.model_copy(update={"trans_noise_per_sqrt_m": 0.05})
    errors = _end_errors(_straight(36.0), spec, range(300))[:, 0]
    # |N(0, s^2)| has RMS s: s = 0.05 * sqrt(36) = 0.3 m
    assert math.sqrt(np.mean(errors**2)) == pytest.approx(0.3, rel=0.15)


def test_defaults_drift_by_metres_and_tens_of_degrees_on_a_100m_loop() -> None:
    errors = _end_errors(_square(25.0), OdometrySpec(), range(50))
    assert 1.0 < np.median(errors[:, 0]) < 30.0
    assert 10.0 < np.degrees(np.median(np.abs(errors[:, 1]))) < 60.0


def test_same_seed_same_bits_other_seed_differs() -> None:
    truth = _square(5.0)
    first = drifting_odometry(truth, OdometrySpec(), np.random.default_rng(11))
    again = drifting_odometry(truth, OdometrySpec(), np.random.default_rng(11))
    other = drifting_odometry(truth, OdometrySpec(), np.random.default_rng(12))
    assert first.tobytes() == again.tobytes()
    assert not np.array_equal(first, other)

"""Ray casting against analytic distances in a known room."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from core.tours.format import LaserGeometry, Pose2
from core.tours.recipes import VectorWorldSpec
from core.tours.simulation.ray_casting import cast_rays, simulate_scans
from core.tours.simulation.world import vector_world

RES = 0.05
THICK = 0.1  # inner faces at x = 0.05, 9.95 and y = 0.05, 5.95


def _room(sim: SimpleNamespace, **extra: object) -> object:
    return vector_world(
        VectorWorldSpec(
            name="room", walls=sim.ROOM_WALLS, resolution_m=RES, wall_thickness_m=THICK, **extra
        )
    )


def _analytic(x: float, y: float, angles: np.ndarray) -> np.ndarray:
    """Distance from (x, y) to the inner faces of the 10 x 6 room along each angle."""
    low, high_x, high_y = THICK / 2, 10.0 - THICK / 2, 6.0 - THICK / 2
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (high_x - x) / c, (low - x) / c)
        ty = np.where(s > 0, (high_y - y) / s, (low - y) / s)
    return np.minimum(
        np.where(np.abs(c) > 1e-12, tx, np.inf), np.where(np.abs(s) > 1e-12, ty, np.inf)
    )


@pytest.mark.parametrize("x, y", [(3.0, 2.0), (7.33, 4.1), (0.6, 5.2)])
def test_every_beam_matches_the_analytic_distance(sim: SimpleNamespace, x: float, y: float) -> None:
    angles = np.linspace(-math.pi, math.pi, 361)
    ranges = cast_rays(_room(sim), np.tile([[x, y]], (len(angles), 1)), angles, 30.0)
    expected = _analytic(x, y, angles)
    # a rasterized wall face is within one cell of the true face; along a grazing beam
    # that cell error stretches by 1/|cos| of the incidence, hence the relative term
    assert np.all(np.abs(ranges - expected) <= RES * 1.5 + 0.02 * expected)
    assert np.median(np.abs(ranges - expected)) < RES


def test_beyond_range_and_outdoor_are_nan(sim: SimpleNamespace) -> None:
    world = _room(sim)
    ranges = cast_rays(
        world, np.array([[3.0, 3.0], [3.0, 3.0]]), np.array([0.0, math.pi]), range_max_m=5.0
    )
    assert math.isnan(ranges[0]) and ranges[1] == pytest.approx(2.95, abs=RES)
    open_room = _room(sim, outdoor=[[(8, -1), (11, -1), (11, 7), (8, 7)]])
    ranges = cast_rays(
        open_room, np.array([[3.0, 3.0]] * 2), np.array([0.0, math.pi / 2]), range_max_m=30.0
    )
    assert math.isnan(ranges[0])  # the east wall lies outdoors: nothing to hit
    assert ranges[1] == pytest.approx(2.95, abs=RES)


def test_scans_follow_the_mount_noise_and_millimetres(sim: SimpleNamespace) -> None:
    laser = LaserGeometry(
        mount=Pose2(x=0.5, y=0.0, theta=0.0),
        angle_min=0.0,
        angle_increment=math.pi / 2,
        beam_count=2,
        range_max=30.0,
    )
    poses = np.tile([[3.0, 2.0, 0.0]], (2000, 1))
    noisy = simulate_scans(_room(sim), poses, laser, 0.01, np.random.default_rng(7))
    assert noisy.shape == (2000, 2)
    assert np.all(np.round(noisy * 1000) == noisy * 1000)
    forward, left = noisy[:, 0], noisy[:, 1]
    assert forward.mean() == pytest.approx(9.95 - 3.5, abs=RES)  # from the laser, not base
    assert left.mean() == pytest.approx(3.95, abs=RES)
    assert forward.std() == pytest.approx(0.01, rel=0.1)
    again = simulate_scans(_room(sim), poses, laser, 0.01, np.random.default_rng(7))
    np.testing.assert_array_equal(noisy, again)

"""Route following: every waypoint reached, walking speed, turn limit, pauses, walls."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from core.errors import ConfigError
from core.se2 import wrap_angle
from core.tours.recipes import RouteSpec, VectorWorldSpec
from core.tours.simulation.route import PASS_RADIUS_M, STOP_RADIUS_M, follow_route
from core.tours.simulation.world import vector_world

RATE_HZ = 20.0


@pytest.fixture
def ring(sim: SimpleNamespace) -> object:
    return vector_world(VectorWorldSpec(name="ring", walls=sim.RING_WALLS))


def test_reaches_every_waypoint_at_walking_speed(ring: object, sim: SimpleNamespace) -> None:
    route = RouteSpec(waypoints=sim.RING_LAP, speed_mps=1.2, max_turn_rate_rps=0.8)
    trajectory = follow_route(route, ring, RATE_HZ)
    assert len(trajectory.waypoint_times_s) == len(sim.RING_LAP)
    assert list(trajectory.waypoint_times_s) == sorted(trajectory.waypoint_times_s)
    for k, (x, y) in enumerate(sim.RING_LAP):
        at = trajectory.poses_at(np.array([trajectory.waypoint_times_s[k]]))[0]
        last = k == len(sim.RING_LAP) - 1
        assert math.hypot(at[0] - x, at[1] - y) <= (
            STOP_RADIUS_M if last or k == 0 else PASS_RADIUS_M
        )
    assert 120.0 < trajectory.path_length_m() < 126.0
    step_speed = np.hypot(*np.diff(trajectory.T_world_base[:, :2], axis=0).T) * RATE_HZ
    assert step_speed.max() <= 1.2 + 1e-9
    assert 0.85 * 1.2 < trajectory.path_length_m() / trajectory.duration_s <= 1.2
    assert np.all(ring.free_mask(trajectory.T_world_base[:, 0], trajectory.T_world_base[:, 1]))


def test_turn_rate_is_capped_and_sharp_corners_turn_in_place(ring: object) -> None:
    route = RouteSpec(waypoints=[(2, 2), (30, 2), (2, 2.5)], max_turn_rate_rps=0.5)
    trajectory = follow_route(route, ring, RATE_HZ)
    turn_rate = np.abs(wrap_angle(np.diff(trajectory.T_world_base[:, 2]))) * RATE_HZ
    assert turn_rate.max() <= 0.5 + 1e-9
    speed = np.hypot(*np.diff(trajectory.T_world_base[:, :2], axis=0).T) * RATE_HZ
    in_place = (turn_rate > 0.49) & (speed < 0.01)
    # the first half of the U-turn (pi / 2 at 0.5 rad/s = 3.1 s) is turned on the spot
    assert in_place.sum() / RATE_HZ > 2.5
    assert trajectory.T_world_base[:, 0].max() < 30.0 + 0.6  # brakes, small overshoot


def test_pauses_hold_the_pose(ring: object, sim: SimpleNamespace) -> None:
    plain = follow_route(RouteSpec(waypoints=sim.RING_LAP), ring, RATE_HZ)
    paused = follow_route(RouteSpec(waypoints=sim.RING_LAP, pause_s={2: 5.0}), ring, RATE_HZ)
    reached = paused.waypoint_times_s[2]
    held = paused.poses_at(np.array([reached, reached + 4.9]))
    np.testing.assert_allclose(held[0], held[1])
    assert paused.duration_s > plain.duration_s + 5.0


def test_route_through_a_wall_names_the_segment(ring: object) -> None:
    route = RouteSpec(waypoints=[(2, 2), (38, 2), (20, 15)])
    with pytest.raises(
        ConfigError,
        match=r"route\.json: the route from waypoint 1 "
        r"\(38\.0, 2\.0\) to waypoint 2 \(20\.0, 15\.0\)",
    ):
        follow_route(route, ring, RATE_HZ, where="route.json")

"""Route following: a walking robot steered through waypoints, sampled at a fixed rate.

The controller heads for the current waypoint: turn rate proportional to the heading error
and capped at ``max_turn_rate_rps``; forward speed ``speed_mps * cos(error)^2``, zero when
the error exceeds 90 degrees (so sharp corners are turned almost in place), with limited
acceleration and braking. A waypoint counts as reached within ``PASS_RADIUS_M`` (or
``STOP_RADIUS_M`` for the last one and those with a pause, which the robot brakes for).
The unicycle is integrated along the chord at the mid-step heading, matching the odometry
model in ``core.tours.simulation.odometry_drift``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.errors import ConfigError
from core.se2 import wrap_angle
from core.tours.recipes import RouteSpec
from core.tours.simulation.world import World

PASS_RADIUS_M = 0.3
STOP_RADIUS_M = 0.1
HEADING_GAIN_PER_S = 2.5
ACCEL_MPS2 = 0.6
BRAKE_MPS2 = 2.0
_TIME_FACTOR = 4.0  # give up when the route takes this many times its nominal duration


@dataclass(frozen=True)
class Trajectory:
    """True poses ``T_world_base`` (N, 3) at times ``t_s`` (N,) and when waypoints were hit.

    ``segment[k]`` is the waypoint the robot was heading for at sample k (0 before it
    starts); ``waypoint_times_s[i]`` is when waypoint i was reached (0.0 for the start).
    """

    t_s: np.ndarray
    T_world_base: np.ndarray
    segment: np.ndarray
    waypoint_times_s: tuple[float, ...]

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])

    def path_length_m(self) -> float:
        """Distance travelled, metres."""
        return float(np.sum(np.hypot(*np.diff(self.T_world_base[:, :2], axis=0).T)))

    def poses_at(self, t_s: np.ndarray) -> np.ndarray:
        """True poses (M, 3) at times ``t_s`` (M,), linearly interpolated."""
        return interpolate_poses(t_s, self.t_s, self.T_world_base)


def interpolate_poses(t_query_s: np.ndarray, t_s: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Poses (N, 3) sampled at ``t_s`` interpolated at ``t_query_s`` (heading unwrapped)."""
    theta = np.unwrap(poses[:, 2])
    return np.stack(
        [
            np.interp(t_query_s, t_s, poses[:, 0]),
            np.interp(t_query_s, t_s, poses[:, 1]),
            wrap_angle(np.interp(t_query_s, t_s, theta)),
        ],
        axis=1,
    )


@dataclass
class _Walker:
    """The controller's mutable state while it walks the route (private to this module)."""

    x: float
    y: float
    theta: float
    v: float = 0.0

    def step(
        self, goal: tuple[float, float], must_stop: bool, route: RouteSpec, dt: float
    ) -> float:
        """Advance one sample toward ``goal``; returns the remaining distance (m)."""
        dx, dy = goal[0] - self.x, goal[1] - self.y
        error = float(wrap_angle(math.atan2(dy, dx) - self.theta))
        turn = float(
            np.clip(HEADING_GAIN_PER_S * error, -route.max_turn_rate_rps, route.max_turn_rate_rps)
        )
        v_cmd = route.speed_mps * max(0.0, math.cos(error)) ** 2
        if must_stop:
            v_cmd = min(v_cmd, math.sqrt(2.0 * BRAKE_MPS2 * math.hypot(dx, dy)))
        self.v += float(np.clip(v_cmd - self.v, -BRAKE_MPS2 * dt, ACCEL_MPS2 * dt))
        mid = self.theta + 0.5 * turn * dt
        self.x += self.v * dt * math.cos(mid)
        self.y += self.v * dt * math.sin(mid)
        self.theta = float(wrap_angle(self.theta + turn * dt))
        return math.hypot(goal[0] - self.x, goal[1] - self.y)


def _nominal_duration_s(route: RouteSpec) -> float:
    points = np.asarray(route.waypoints, dtype=float)
    length = float(np.sum(np.hypot(*np.diff(points, axis=0).T)))
    return length / route.speed_mps + sum(route.pause_s.values())


def follow_route(
    route: RouteSpec, world: World, rate_hz: float, where: str = "route"
) -> Trajectory:
    """Walk the route at ``rate_hz`` samples per second; ConfigError if it hits a wall."""
    dt = 1.0 / rate_hz
    points = [(float(x), float(y)) for x, y in route.waypoints]
    first = math.atan2(points[1][1] - points[0][1], points[1][0] - points[0][0])
    walker = _Walker(points[0][0], points[0][1], first)
    samples, segments, reached = [(walker.x, walker.y, walker.theta)], [0], [0.0]
    _pause(samples, segments, route.pause_s.get(0, 0.0), dt, 0)
    budget = int(_TIME_FACTOR * _nominal_duration_s(route) / dt + 60.0 / dt)
    for target in range(1, len(points)):
        must_stop = target == len(points) - 1 or route.pause_s.get(target, 0.0) > 0.0
        radius = STOP_RADIUS_M if must_stop else PASS_RADIUS_M
        while walker.step(points[target], must_stop, route, dt) > radius:
            samples.append((walker.x, walker.y, walker.theta))
            segments.append(target)
            if len(samples) > budget:
                raise ConfigError(
                    f"{where}: the robot cannot reach waypoint {target} "
                    f"{points[target]} (still {len(samples) * dt:.0f} s in)"
                )
        samples.append((walker.x, walker.y, walker.theta))
        segments.append(target)
        reached.append((len(samples) - 1) * dt)
        walker.v = 0.0 if must_stop else walker.v
        _pause(samples, segments, route.pause_s.get(target, 0.0), dt, target)
    trajectory = Trajectory(
        t_s=np.arange(len(samples)) * dt,
        T_world_base=np.array(samples),
        segment=np.array(segments),
        waypoint_times_s=tuple(reached),
    )
    check_free(trajectory, world, points, where)
    return trajectory


def _pause(samples: list, segments: list, pause_s: float, dt: float, segment: int) -> None:
    """Hold the last pose for ``pause_s`` seconds (whole samples)."""
    for _ in range(int(round(pause_s / dt))):
        samples.append(samples[-1])
        segments.append(segment)


def check_free(
    trajectory: Trajectory, world: World, points: list[tuple[float, float]], where: str
) -> None:
    """ConfigError naming the waypoint segment of the first pose inside a wall."""
    poses = trajectory.T_world_base
    blocked = np.flatnonzero(~world.free_mask(poses[:, 0], poses[:, 1]))
    if blocked.size == 0:
        return
    k = int(blocked[0])
    to = int(trajectory.segment[k])
    start = max(to - 1, 0)
    raise ConfigError(
        f"{where}: the route from waypoint {start} {points[start]} to waypoint {to} "
        f"{points[to]} runs into a wall (or off the map) at ({poses[k, 0]:.2f}, "
        f"{poses[k, 1]:.2f}) m, t = {trajectory.t_s[k]:.2f} s"
    )

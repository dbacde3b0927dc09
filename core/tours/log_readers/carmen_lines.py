"""The lines of a CARMEN text log, parsed one at a time (no file, no time ordering).

Layouts, as seen in the Radish logs (every message ends ``ipc_t host logger_t``):
* ``FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_t host logger_t``;
* ``ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode
  n r_1..r_n m rem_1..rem_m laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv
  forward_safety side_safety turn_axis ipc_t host logger_t``;
* ``ODOM x y theta tv rv accel ipc_t host logger_t``.
Lengths are metres, angles radians. A range token may read ``nan`` or ``inf`` or be negative
(drivers write invalid readings so): it is kept as read, and the reader writes it as null.
A parse error is a ``MalformedLine`` whose message says
what is wrong; the reader (``core.tours.log_readers.carmen``) adds the file and line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core.tours.format import OdometryMessage, Pose2

FLASER_RANGE_MAX_M = 80.0
LASER_TYPES = ("FLASER", "ROBOTLASER1")
SKIPPED_TYPES = ("NEFF", "SYNC", "TRUEPOS", "RLASER")
ODOM_TOKENS = 10
FLASER_EXTRA_TOKENS = 11  # "FLASER", n, 6 pose numbers, 3 trailing timestamp tokens
ROBOTLASER1_TAIL_TOKENS = 14  # laser pose 3, robot pose 3, 5 velocities/safety, 3 stamps


class MalformedLine(ValueError):
    """A line that cannot be read; the message says what is wrong (no file or line)."""


def carmen_beam_increment(beam_count: int) -> float:
    """Beam spacing in radians of a CARMEN 180-degree scan with ``beam_count`` beams."""
    return math.pi / (beam_count - 1) if beam_count % 2 == 1 else math.pi / beam_count


def number(token: str, what: str) -> float:
    """``token`` as a finite float, or MalformedLine naming ``what``."""
    try:
        value = float(token)
    except ValueError:
        raise MalformedLine(f"{what}: {token!r} is not a number") from None
    if not math.isfinite(value):
        raise MalformedLine(f"{what}: {token!r} is not finite")
    return value


def _count(token: str, what: str) -> int:
    value = number(token, what)
    if value != int(value) or value < 0:
        raise MalformedLine(f"{what}: {token!r} is not a count")
    return int(value)


def pose_of(tokens: list[str], what: str) -> Pose2:
    """Three tokens (x, y, theta) as a pose; MalformedLine naming ``what``."""
    x, y, theta = (number(token, what) for token in tokens)
    return Pose2(x=x, y=y, theta=theta)


@dataclass(frozen=True)
class LaserLine:
    """One parsed laser line: raw ranges in metres, geometry, odom pose and both stamps."""

    kind: str
    ranges_m: list[float]
    odom: Pose2
    ipc_t: float
    logger_t: float
    angle_min: float = -math.pi / 2
    angle_increment: float | None = None
    range_max_m: float | None = None
    mount: Pose2 | None = None


def _ranges(tokens: list[str], kind: str) -> list[float]:
    """Raw ranges; ``nan``, ``inf`` and negative readings are kept for the reader to null."""
    if len(tokens) < 2:
        raise MalformedLine(f"{kind}: {len(tokens)} ranges, a scan needs at least 2")
    ranges = []
    for k, token in enumerate(tokens):
        try:
            ranges.append(float(token))
        except ValueError:
            raise MalformedLine(f"{kind} range {k}: {token!r} is not a number") from None
    return ranges


def parse_flaser(tokens: list[str]) -> LaserLine:
    """Parse the tokens of a FLASER line."""
    if len(tokens) < 2:
        raise MalformedLine("FLASER: no beam count")
    n = _count(tokens[1], "FLASER beam count")
    if len(tokens) != n + FLASER_EXTRA_TOKENS:
        raise MalformedLine(
            f"FLASER: {len(tokens)} tokens, expected {n + FLASER_EXTRA_TOKENS} for {n} ranges"
        )
    return LaserLine(
        "FLASER",
        _ranges(tokens[2 : 2 + n], "FLASER"),
        odom=pose_of(tokens[n + 5 : n + 8], "FLASER odom pose"),
        ipc_t=number(tokens[-3], "FLASER ipc timestamp"),
        logger_t=number(tokens[-1], "FLASER logger timestamp"),
    )


def _mount(laser: Pose2, robot: Pose2) -> Pose2:
    """T_base_laser from the laser's and the robot's poses in the odometry frame."""
    c, s = math.cos(robot.theta), math.sin(robot.theta)
    dx, dy = laser.x - robot.x, laser.y - robot.y
    dtheta = math.atan2(math.sin(laser.theta - robot.theta), math.cos(laser.theta - robot.theta))
    return Pose2(x=c * dx + s * dy, y=-s * dx + c * dy, theta=dtheta)


def parse_robotlaser1(tokens: list[str]) -> LaserLine:
    """Parse the tokens of a ROBOTLASER1 line (layout in the module docstring)."""
    if len(tokens) < 9:
        raise MalformedLine(f"ROBOTLASER1: {len(tokens)} tokens, too few for the header")
    start, fov, resolution, range_max = (number(t, "ROBOTLASER1 geometry") for t in tokens[2:6])
    n = _count(tokens[8], "ROBOTLASER1 beam count")
    if len(tokens) < 10 + n:
        raise MalformedLine(f"ROBOTLASER1: {len(tokens)} tokens, too few for {n} ranges")
    remissions = _count(tokens[9 + n], "ROBOTLASER1 remission count")
    tail = tokens[10 + n + remissions :]
    if len(tail) != ROBOTLASER1_TAIL_TOKENS:
        expected = 10 + n + remissions + ROBOTLASER1_TAIL_TOKENS
        raise MalformedLine(
            f"ROBOTLASER1: {len(tokens)} tokens, expected {expected} for {n}"
            f" ranges and {remissions} remissions"
        )
    laser, robot = pose_of(tail[0:3], "ROBOTLASER1 laser pose"), pose_of(tail[3:6], "robot pose")
    return LaserLine(
        "ROBOTLASER1",
        _ranges(tokens[9 : 9 + n], "ROBOTLASER1"),
        odom=robot,
        ipc_t=number(tail[-3], "ROBOTLASER1 ipc timestamp"),
        logger_t=number(tail[-1], "ROBOTLASER1 logger timestamp"),
        angle_min=start,
        angle_increment=resolution,
        range_max_m=range_max,
        mount=_mount(laser, robot),
    )


def parse_odom(tokens: list[str]) -> OdometryMessage:
    """Parse the tokens of an ODOM line."""
    if len(tokens) != ODOM_TOKENS:
        raise MalformedLine(f"ODOM: {len(tokens)} tokens, expected {ODOM_TOKENS}")
    pose = pose_of(tokens[1:4], "ODOM pose")
    return OdometryMessage(
        t=number(tokens[-1], "ODOM logger timestamp"), x=pose.x, y=pose.y, theta=pose.theta
    )


LASER_PARSERS = {"FLASER": parse_flaser, "ROBOTLASER1": parse_robotlaser1}

"""Plausibility bounds on what a session takes, checked before any engine sees it.

The tour format's models refuse NaN and infinities; these bounds refuse the finite numbers
that would still break a session: a laser of fifty million beams (the engines allocate per
beam), coordinates whose squares overflow (NaN maps), a time of 1e308 after which every
message is "before the previous one", an utterance longer than anyone says at once. A
message's time is also checked against the session's clock: never back, and never more
than a horizon ahead, so one bad stamp cannot poison the clock.
"""

from __future__ import annotations

import math

from app.session.errors import ProtocolError, SessionConflict
from core.tours.format import (
    LaserGeometry,
    Message,
    OdometryMessage,
    Pose2,
    ScanMessage,
    TourHeader,
    TruePoseMessage,
    UtteranceMessage,
)

MAX_BEAMS = 8192  # the densest 2D LIDARs sweep a few thousand beams
MAX_RANGE_M = 1000.0
MAX_COORDINATE_M = 1e6  # a thousand kilometres of odometry
MAX_HEADING_RAD = 1e6  # unwrapped headings keep growing; their squares stay finite
MAX_TIME_S = 1e10  # Unix time in the year 2286
MAX_UTTERANCE_CHARS = 500  # a guide describes a place in a sentence or two (the viewer says so too)
MAX_REGIONS = 10_000


def _check_pose(pose: Pose2 | OdometryMessage | TruePoseMessage, what: str) -> None:
    if abs(pose.x) > MAX_COORDINATE_M or abs(pose.y) > MAX_COORDINATE_M:
        raise ProtocolError(f"{what}: x and y must be within ±{MAX_COORDINATE_M:g} m")
    if abs(pose.theta) > MAX_HEADING_RAD:
        raise ProtocolError(f"{what}: theta must be within ±{MAX_HEADING_RAD:g} rad")


def check_laser(laser: LaserGeometry, what: str = "laser") -> None:
    """A laser the engines can hold: beam count, ranges and angles within bounds."""
    if laser.beam_count > MAX_BEAMS:
        raise ProtocolError(f"{what}: beam_count {laser.beam_count} exceeds {MAX_BEAMS}")
    if laser.range_max > MAX_RANGE_M or laser.range_min >= laser.range_max:
        raise ProtocolError(
            f"{what}: ranges must satisfy 0 <= range_min < range_max <= {MAX_RANGE_M:g} m"
        )
    if abs(laser.angle_min) > 10.0 or not 0 < abs(laser.angle_increment) <= math.pi:
        raise ProtocolError(
            f"{what}: angle_min must be within ±10 rad and angle_increment within (0, pi] rad"
        )
    _check_pose(laser.mount, f"{what}.mount")


def check_header(header: TourHeader) -> None:
    """A header a session can map: its laser, node spacing and regions within bounds."""
    check_laser(header.laser, "header.laser")
    if header.node_spacing_m is not None and header.node_spacing_m > 1000.0:
        raise ProtocolError("header: node_spacing_m must be at most 1000 m")
    if len(header.regions) > MAX_REGIONS:
        raise ProtocolError(f"header: at most {MAX_REGIONS} regions")
    for region in header.regions:
        if any(abs(v) > MAX_COORDINATE_M for xy in region.polygon for v in xy):
            raise ProtocolError(
                f"header: region {region.id!r} lies outside ±{MAX_COORDINATE_M:g} m"
            )


def check_message(message: Message) -> None:
    """A message within bounds: its time, poses, own laser and text (ProtocolError)."""
    if abs(message.t) > MAX_TIME_S:
        raise ProtocolError(f"{message.type}: t must be within ±{MAX_TIME_S:g} s")
    if isinstance(message, OdometryMessage | TruePoseMessage):
        _check_pose(message, message.type)
    elif isinstance(message, ScanMessage):
        if message.odom is not None:
            _check_pose(message.odom, "scan.odom")
        if message.laser is not None:
            check_laser(message.laser, "scan.laser")
    elif isinstance(message, UtteranceMessage) and len(message.text) > MAX_UTTERANCE_CHARS:
        raise ProtocolError(f"utterance: text longer than {MAX_UTTERANCE_CHARS} characters")
    elif isinstance(message, UtteranceMessage) and message.audio is not None:  # a tour's own
        raise ProtocolError("utterance: an audio clip is for tour files: send its transcript")


def check_time(kind: str, t: float, last_t: float | None, horizon_s: float) -> None:
    """``t`` (s) follows the session's clock ``last_t``: not before it, at most ``horizon_s``
    after it (SessionConflict); the clock is the caller's, untouched on refusal."""
    if last_t is None:
        return
    if t < last_t:
        raise SessionConflict(f"{kind}: time {t} is before the previous message's {last_t}")
    if t - last_t > horizon_s:
        raise SessionConflict(
            f"{kind}: time {t} is {t - last_t:.6g} s after the previous message's {last_t}"
            f" (more than the {horizon_s:g} s horizon)"
        )

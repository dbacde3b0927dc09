"""Plausibility bounds: headers, messages and the session clock refuse the finite values
that would still break a session."""

from __future__ import annotations

import math
import re

import pytest

from app.session.errors import ProtocolError, SessionConflict
from app.session.limits import MAX_BEAMS, check_header, check_message, check_time
from core.tours.format import (
    LaserGeometry,
    OdometryMessage,
    Pose2,
    Provenance,
    ScanMessage,
    TourHeader,
    UtteranceMessage,
)


def header(**laser: float) -> TourHeader:
    geometry = {"angle_min": -math.pi / 2, "angle_increment": 0.01, "beam_count": 360}
    return TourHeader(
        name="t",
        laser=LaserGeometry(**{**geometry, "range_max": 30.0, **laser}),
        provenance=Provenance(source="test", generator="test"),
        license="CC0",
    )


def test_a_real_header_passes() -> None:
    check_header(header())


@pytest.mark.parametrize(
    "laser, reason",
    [
        ({"beam_count": 50_000_000}, f"beam_count 50000000 exceeds {MAX_BEAMS}"),
        ({"range_max": 1e300}, "range_min < range_max <= 1000"),
        ({"angle_increment": 0.0}, "angle_increment within (0, pi]"),
        ({"angle_min": 1e308}, "angle_min must be within"),
    ],
)
def test_implausible_lasers_are_refused(laser: dict, reason: str) -> None:
    with pytest.raises(ProtocolError, match=re.escape(reason)):
        check_header(header(**laser))


@pytest.mark.parametrize(
    "message, reason",
    [
        (OdometryMessage(t=0, x=1e308, y=0, theta=0), "odometry: x and y must be within"),
        (OdometryMessage(t=1e308, x=0, y=0, theta=0), "odometry: t must be within"),
        (OdometryMessage(t=0, x=0, y=0, theta=1e300), "theta must be within"),
        (ScanMessage(t=0, ranges=[1.0], odom=Pose2(x=0, y=-1e200, theta=0)), "scan.odom"),
        (UtteranceMessage(t=0, text="gym " * 1000), "longer than 500 characters"),
        (
            UtteranceMessage(t=0, text="gym", source="speech", audio="/etc/a.wav"),
            "audio clip is for tour files",
        ),
    ],
)
def test_implausible_messages_are_refused(message: object, reason: str) -> None:
    with pytest.raises(ProtocolError, match=re.escape(reason)):
        check_message(message)  # type: ignore[arg-type]


def test_the_clock_never_goes_back_nor_jumps_past_the_horizon() -> None:
    check_time("odometry", 5.0, None, 60.0)
    check_time("odometry", 65.0, 5.0, 60.0)
    with pytest.raises(SessionConflict, match="before the previous message's 5.0"):
        check_time("odometry", 4.0, 5.0, 60.0)
    with pytest.raises(SessionConflict, match="more than the 60 s horizon"):
        check_time("odometry", 1e308, 5.0, 60.0)

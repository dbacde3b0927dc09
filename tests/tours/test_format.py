"""The tour format's models: conventions, geometry helpers, and the published schema."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from core.tours.format import (
    MESSAGE_ADAPTER,
    LaserGeometry,
    Pose2,
    ScanMessage,
    TourHeader,
    tour_json_schema,
)

DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_docs_schema_is_generated_from_the_models() -> None:
    published = json.loads((DOCS / "tour_format.schema.json").read_text())
    assert published == tour_json_schema(), "run `semantic-maps schema` and commit docs/"


def test_schema_names_every_line_type() -> None:
    mapping = tour_json_schema()["discriminator"]["mapping"]
    assert set(mapping) == {"header", "odometry", "scan", "utterance", "true_pose", "true_relation"}


def test_beam_angles_follow_the_geometry() -> None:
    laser = LaserGeometry(
        angle_min=-math.pi / 2, angle_increment=math.pi / 180, beam_count=180, range_max=30
    )
    angles = laser.beam_angles_rad()
    assert angles.shape == (180,)
    assert angles[0] == pytest.approx(-math.pi / 2)
    assert np.diff(angles) == pytest.approx(np.full(179, math.pi / 180))


def test_header_frames_are_rep103_and_fixed() -> None:
    frames = TourHeader.model_fields["frames"].default
    assert (frames.standard, frames.x_axis, frames.y_axis) == ("REP-103", "forward", "left")
    with pytest.raises(ValidationError):
        LaserGeometry(angle_min=0, angle_increment=0.1, beam_count=0, range_max=30)


def _laser(beams: int = 3, **changes) -> LaserGeometry:
    fields = dict(angle_min=-1.0, angle_increment=0.5, beam_count=beams, range_max=30.0)
    return LaserGeometry(**(fields | changes))


def test_scan_without_own_laser_is_written_as_before_the_field_existed() -> None:
    scan = ScanMessage(t=1.0, ranges=[1.0, None, 2.0])
    assert scan.model_dump_json() == '{"t":1.0,"type":"scan","ranges":[1.0,null,2.0],"odom":null}'
    assert scan.geometry(_laser()) == _laser()


def test_scan_with_own_laser_round_trips_and_must_fit_it() -> None:
    own = _laser(2, angle_min=-0.25)
    scan = ScanMessage(t=1.0, ranges=[1.0, 2.0], laser=own)
    assert MESSAGE_ADAPTER.validate_json(scan.model_dump_json()) == scan
    assert scan.geometry(_laser()) is own
    with pytest.raises(ValidationError, match="2 ranges, the scan's own laser has 3 beams"):
        ScanMessage(t=1.0, ranges=[1.0, 2.0], laser=_laser(3))


def test_geometries_match_within_a_tolerance_on_every_number() -> None:
    base = _laser(mount=Pose2(x=0.22, y=0.0, theta=0.0))
    near = _laser(mount=Pose2(x=0.220004, y=0.0, theta=2 * math.pi - 1e-6))
    assert base.matches(near, tolerance=1e-5) and not base.matches(near)
    assert not base.matches(_laser(4), tolerance=1.0)
    assert not base.matches(_laser(range_max=29.0, mount=base.mount), tolerance=1e-5)

"""The tour format's models: conventions, geometry helpers, and the published schema."""

from __future__ import annotations

import gzip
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
    UtteranceMessage,
    tour_json_schema,
)
from core.tours.io import encode_line, parse_message
from core.tours.samples import resolve_tour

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


def test_utterances_without_speech_fields_are_written_as_before_they_existed() -> None:
    said = UtteranceMessage(t=2.0, text="This is the gym", source="speech")
    assert said.model_dump_json() == (
        '{"t":2.0,"type":"utterance","text":"This is the gym","source":"speech","meaning":null}'
    )
    with gzip.open(resolve_tour("stata_floor1"), "rt", encoding="utf-8") as tour:
        lines = [line for line in tour if '"type":"utterance"' in line]
    assert lines and all(encode_line(parse_message(line)) == line.rstrip("\n") for line in lines)


def test_spoken_utterance_with_its_n_best_round_trips() -> None:
    said = UtteranceMessage(
        t=2.0,
        text="this is the gym",
        source="speech",
        confidence=0.4,
        alternatives=[
            {"text": "is this the gym", "confidence": 0.6},
            {"text": "this is the gym", "confidence": 0.4, "model": "general"},
        ],
        chosen=1,
    )
    assert MESSAGE_ADAPTER.validate_json(said.model_dump_json()) == said
    assert said.alternatives[1].model == "general"


@pytest.mark.parametrize(
    ("fields", "reason"),
    [
        ({"confidence": 0.5}, "need source 'speech'"),
        ({"source": "speech", "chosen": 0}, "chosen 0: only 0 alternatives"),
        (
            {"source": "speech", "alternatives": [{"text": "a", "confidence": 0.1}] * 21},
            "at most 20",
        ),
        (
            {"source": "speech", "alternatives": [{"text": "a" * 501, "confidence": 0.1}]},
            "at most 500",
        ),
        ({"source": "speech", "confidence": -0.1}, "greater than or equal to 0"),
    ],
)
def test_speech_fields_are_checked(fields: dict, reason: str) -> None:
    with pytest.raises(ValidationError, match=reason):
        UtteranceMessage.model_validate({"t": 1.0, "text": "this is the gym", **fields})


def test_geometries_match_within_a_tolerance_on_every_number() -> None:
    base = _laser(mount=Pose2(x=0.22, y=0.0, theta=0.0))
    near = _laser(mount=Pose2(x=0.220004, y=0.0, theta=2 * math.pi - 1e-6))
    assert base.matches(near, tolerance=1e-5) and not base.matches(near)
    assert not base.matches(_laser(4), tolerance=1.0)
    assert not base.matches(_laser(range_max=29.0, mount=base.mount), tolerance=1e-5)

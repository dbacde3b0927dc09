"""The tour format's models: conventions, geometry helpers, and the published schema."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from core.tours.format import LaserGeometry, TourHeader, tour_json_schema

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

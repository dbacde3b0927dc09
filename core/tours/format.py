"""The narrated-tour log format, versions 1 and 2 (2: utterances may name audio clips).

A tour file is one header line followed by time-ordered messages, one JSON object a line,
each tagged by ``type``. Every line is a pydantic model below; ``docs/tour_format.md``
explains the format and ``docs/tour_format.schema.json`` is generated from these models.

Conventions (REP-103): x forward, y left, angles counter-clockwise in radians, lengths in
metres, time in seconds. A scan range that has no return (nothing within ``range_max``, or
a reading the sensor flagged invalid) is written as ``null``. A scan laid out unlike the
header's laser (a scanner sweeping in offset sub-scans; a log line with its own geometry)
carries its own ``laser``; ``ScanMessage.geometry`` picks the one that applies.
"""

from __future__ import annotations

import math
from typing import Annotated, Final, Literal, cast

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    TypeAdapter,
    field_validator,
    model_serializer,
    model_validator,
)

FORMAT_NAME: Final = "semantic-maps-tour"
FORMAT_VERSION: Final = 1  # what tours are written as, unless an utterance names audio:
AUDIO_VERSION: Final = 2  # the version whose utterances may name an audio clip

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]


class _Value(BaseModel):
    """Immutable, strict base: unknown fields and NaN/inf are rejected."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class Pose2(_Value):
    """A planar pose: position in metres, heading in radians (counter-clockwise)."""

    x: float
    y: float
    theta: float


class LaserGeometry(_Value):
    """Where the 2D LIDAR sits on the robot and how its beams are laid out.

    Beam k points at ``angle_min + k * angle_increment`` in the laser frame; ``mount`` is
    T_base_laser, the laser's pose in the robot's base frame.
    """

    mount: Pose2 = Pose2(x=0.0, y=0.0, theta=0.0)
    angle_min: float
    angle_increment: float
    beam_count: int = Field(gt=0)
    range_min: float = Field(default=0.0, ge=0.0)
    range_max: float = Field(gt=0.0)

    def beam_angles_rad(self) -> np.ndarray:
        """Beam angles in the laser frame, shape (beam_count,)."""
        return self.angle_min + self.angle_increment * np.arange(self.beam_count)

    def matches(self, other: LaserGeometry, tolerance: float = 0.0) -> bool:
        """Same beam count, and every length (m) and angle (rad) within ``tolerance``."""
        if self.beam_count != other.beam_count:
            return False
        mine, theirs = self._numbers(), other._numbers()
        return all(abs(a - b) <= tolerance for a, b in zip(mine, theirs, strict=True))

    def _numbers(self) -> tuple[float, ...]:
        m = self.mount
        angle = math.remainder(m.theta, math.tau)
        return (
            m.x,
            m.y,
            angle,
            self.angle_min,
            self.angle_increment,
            self.range_min,
            self.range_max,
        )


class FrameConventions(_Value):
    """The conventions every number in the file follows (fixed since version 1)."""

    standard: Literal["REP-103"] = "REP-103"
    x_axis: Literal["forward"] = "forward"
    y_axis: Literal["left"] = "left"
    angles: Literal["radians, counter-clockwise"] = "radians, counter-clockwise"
    lengths: Literal["metres"] = "metres"
    time: Literal["seconds"] = "seconds"


class Provenance(_Value):
    """Where the tour came from, so a file explains itself."""

    source: str = Field(description="e.g. 'simulated' or 'converted from CARMEN log'")
    source_files: list[str] = []
    generator: str = Field(description="program and version that wrote the file")
    attribution: str | None = None
    notes: str | None = None


class Region(_Value):
    """A named region of the ground-truth region map, polygon in world metres."""

    id: str
    label: str = Field(description='what people call it, e.g. "Carrie\'s office"')
    type: str = Field(description="its kind, e.g. 'office'")
    polygon: list[tuple[float, float]] = Field(min_length=3)
    outdoor: bool = False


class UtteranceMeaning(_Value):
    """Ground truth for an utterance: what the guide meant by it."""

    kind: Literal["egocentric", "allocentric"]
    figure_region: str
    relation: str | None = None
    landmark_region: str | None = None
    anticipatory: bool = False


class TourHeader(_Value):
    """First line of a tour file."""

    type: Literal["header"] = "header"
    format: Literal["semantic-maps-tour"] = FORMAT_NAME
    version: Literal[1, 2] = 1  # FORMAT_VERSION; AUDIO_VERSION when utterances name clips
    name: str = Field(min_length=1)
    description: str = ""
    laser: LaserGeometry
    frames: FrameConventions = FrameConventions()
    provenance: Provenance
    license: str
    node_spacing_m: float | None = Field(default=None, gt=0.0)
    regions: list[Region] = []

    def region(self, region_id: str) -> Region:
        """The region with this id (KeyError if absent)."""
        for region in self.regions:
            if region.id == region_id:
                return region
        raise KeyError(region_id)


class _Message(_Value):
    t: FiniteFloat = Field(description="time in seconds")


class OdometryMessage(_Message):
    """Cumulative pose of the robot base in the odometry frame, as robots publish it."""

    type: Literal["odometry"] = "odometry"
    x: float
    y: float
    theta: float


class ScanMessage(_Message):
    """One 2D LIDAR sweep; ``null`` ranges are missing returns.

    ``odom`` is the odometry pose at the scan's time when the log records one with the scan
    (CARMEN FLASER, MRPT); otherwise take it from the odometry messages. ``laser`` is the
    scan's own geometry when it differs from the header's (beam count, angles, range limits
    or mount); None means the header's. It is left out of the JSON when None, so tours
    without it are written exactly as before the field existed.
    """

    type: Literal["scan"] = "scan"
    ranges: list[FiniteFloat | None]
    odom: Pose2 | None = None
    laser: LaserGeometry | None = None

    @field_validator("ranges")
    @classmethod
    def _non_negative(cls, ranges: list[float | None]) -> list[float | None]:
        try:  # C-level min; a None raises at its first comparison (faster than `None in`)
            negative = min(cast(list[float], ranges), default=0.0) < 0.0
        except TypeError:
            negative = min([r for r in ranges if r is not None], default=0.0) < 0.0
        if negative:
            raise ValueError("ranges must be >= 0 (write a missing return as null)")
        return ranges

    @model_validator(mode="after")
    def _ranges_fit_own_laser(self) -> ScanMessage:
        if self.laser is not None and len(self.ranges) != (beams := self.laser.beam_count):
            raise ValueError(f"{len(self.ranges)} ranges, the scan's own laser has {beams} beams")
        return self

    @model_serializer(mode="wrap")
    def _without_absent_laser(self, handler: SerializerFunctionWrapHandler) -> dict:
        data = handler(self)
        if self.laser is None:
            data.pop("laser", None)
        return data

    def geometry(self, header_laser: LaserGeometry) -> LaserGeometry:
        """The geometry this scan was taken with: its own, else the header's."""
        return self.laser or header_laser

    def ranges_m(self, range_max: float = math.inf) -> np.ndarray:
        """Ranges as float64, missing returns and readings >= range_max as NaN."""
        ranges = np.array(self.ranges, dtype=float)  # numpy makes None NaN
        ranges[ranges >= range_max] = np.nan
        return ranges


MAX_ALTERNATIVES, MAX_ALTERNATIVE_CHARS = 20, 500  # a recognizer's n-best; a sentence or two


class SpokenAlternative(_Value):
    """One hypothesis of a transcribed utterance; ``typed``: the guide's correction."""

    text: str = Field(max_length=MAX_ALTERNATIVE_CHARS)
    confidence: float = Field(ge=0.0, le=1.0)
    model: Literal["domain", "general", "typed"] = "domain"


class UtteranceMessage(_Message):
    """Said (``speech``) or typed. Speech may carry its n-best ``alternatives``, the one
    ``chosen`` as ``text``, its ``confidence`` and (version 2) an ``audio`` clip; absent,
    they are left out of the JSON, so older tours are written exactly as before."""

    type: Literal["utterance"] = "utterance"
    text: str
    source: Literal["typed", "speech"] = "typed"
    meaning: UtteranceMeaning | None = None
    confidence: float | None = Field(default=None, ge=0.0, le=1.0)
    alternatives: list[SpokenAlternative] = Field(default=[], max_length=MAX_ALTERNATIVES)
    chosen: int | None = Field(default=None, ge=0, description="index into alternatives")
    audio: str | None = Field(default=None, min_length=1, description="clip, tour-relative")

    @model_validator(mode="after")
    def _speech_fields_fit(self) -> UtteranceMessage:
        spoken = self.confidence is not None or self.alternatives or self.chosen is not None
        if (spoken or self.audio is not None) and self.source != "speech":
            raise ValueError("confidence, alternatives, chosen and audio need source 'speech'")
        if self.chosen is not None and self.chosen >= len(self.alternatives):
            raise ValueError(f"chosen {self.chosen}: only {len(self.alternatives)} alternatives")
        return self

    @model_serializer(mode="wrap")
    def _without_absent_speech(self, handler: SerializerFunctionWrapHandler) -> dict:
        data = handler(self)
        for key in ("confidence", "alternatives", "chosen", "audio"):
            if data.get(key) in (None, []):
                data.pop(key, None)
        return data


class TruePoseMessage(_Message):
    """Ground-truth pose of the robot base in the world frame: the simulator's on simulated
    tours; on real tours a reference trajectory (e.g. a corrected log's poses) at some scans.
    """

    type: Literal["true_pose"] = "true_pose"
    x: float
    y: float
    theta: float


class TrueRelationMessage(_Message):
    """Ground-truth relative pose from the robot at ``t1`` to the robot at ``t2``.

    Freiburg slamevaluation relations; written at ``t = max(t1, t2)``, so it follows both scans.
    """

    type: Literal["true_relation"] = "true_relation"
    t1: FiniteFloat
    t2: FiniteFloat
    dx: float
    dy: float
    dtheta: float


Message = Annotated[
    OdometryMessage | ScanMessage | UtteranceMessage | TruePoseMessage | TrueRelationMessage,
    Field(discriminator="type"),
]
MESSAGE_ADAPTER: TypeAdapter[Message] = TypeAdapter(Message)
MESSAGE_TYPES: tuple[str, ...] = ("odometry", "scan", "utterance", "true_pose", "true_relation")


def tour_json_schema() -> dict:
    """JSON Schema of one tour line: the header or any message."""
    line = TypeAdapter(Annotated[TourHeader | Message, Field(discriminator="type")])
    schema = line.json_schema()
    schema["title"] = f"{FORMAT_NAME} v{FORMAT_VERSION} line"
    schema["description"] = "One line of a tour file: a header first, then messages."
    return schema

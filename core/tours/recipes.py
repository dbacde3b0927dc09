"""The checked-in files a sample tour is made from: world, route, narration, recipe.

A *simulated* tour is a world file, a route file and a narration file, tied together by a
recipe that also sets the sensors and the seed. A *converted* tour is a real log, with
optional ground-truth relations, an optional reference trajectory (a corrected log) and a
narration keyed to scan indices. All are JSON;
paths inside them are relative to the file that names them.

World coordinates are metres in the world frame (REP-103). For CARMEN grid maps the world
frame has its origin at the corner of cell (0, 0), x along the map's first index.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from core.errors import ConfigError
from core.tours.format import UtteranceMeaning

Point = tuple[float, float]


class _Spec(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class RegionSpec(_Spec):
    """A named region in world metres."""

    id: str
    label: str
    type: str
    polygon: list[Point] = Field(min_length=3)
    outdoor: bool = False


class TaggedRegionLabel(_Spec):
    """Label and type given to one polygon of a CARMEN ``.tag`` file (by its tag name)."""

    label: str
    type: str
    id: str | None = Field(default=None, description="region id; defaults to the tag name")
    outdoor: bool = False


class GridWorldSpec(_Spec):
    """A world from a CARMEN ``.cmf`` occupancy grid with ``.tag`` region polygons."""

    kind: Literal["gridmap"] = "gridmap"
    name: str
    map_file: str
    tag_file: str | None = None
    tagged_regions: dict[str, TaggedRegionLabel] = Field(
        default={}, description="tag name -> label/type; tags not listed are not regions"
    )
    regions: list[RegionSpec] = []
    occupied_threshold: float = Field(default=0.5, description="cells above are walls")
    unknown_is_occupied: bool = Field(default=False, description="how to treat -1 cells")
    padding_m: float = Field(default=0.0, ge=0.0, description="free margin added around")
    outdoor: list[list[Point]] = Field(
        default=[], description="polygons cleared of obstacles: the laser sees nothing there"
    )
    walls: list[tuple[float, float, float, float]] = Field(
        default=[], description="extra wall segments (x1, y1, x2, y2) drawn into the grid"
    )
    source: str = ""
    license: str = ""


class VectorWorldSpec(_Spec):
    """A synthetic world of wall segments, rasterized at ``resolution_m`` for ray casting."""

    kind: Literal["vector"] = "vector"
    name: str
    walls: list[tuple[float, float, float, float]]
    regions: list[RegionSpec] = []
    outdoor: list[list[Point]] = []
    resolution_m: float = Field(default=0.05, gt=0.0)
    wall_thickness_m: float = Field(default=0.15, gt=0.0)
    source: str = "synthetic"
    license: str = "CC0-1.0"


WorldSpec = Annotated[GridWorldSpec | VectorWorldSpec, Field(discriminator="kind")]


class RouteSpec(_Spec):
    """Waypoints in world metres, followed smoothly at walking speed."""

    waypoints: list[Point] = Field(min_length=2)
    speed_mps: float = Field(default=1.2, gt=0.0)
    max_turn_rate_rps: float = Field(default=0.8, gt=0.0)
    pause_s: dict[int, float] = Field(default={}, description="waypoint index -> pause")


class NarrationEntry(_Spec):
    """One thing the guide says, when the route reaches a waypoint (or a scan index)."""

    at_waypoint: int | None = None
    at_scan: int | None = None
    text: str
    source: Literal["typed", "speech"] = "typed"
    meaning: UtteranceMeaning | None = None
    audio: str | None = Field(
        default=None, description="a clip of the text spoken (speech), relative to the tour file"
    )


class SpeechSpec(_Spec):
    """How ``make-tours`` speaks a narration's clips (espeak-ng; sox without dither, so a
    clip is made the same each time), written beside the tours."""

    voice: str = "en-us"
    words_per_minute: int = Field(default=150, gt=0)


class NarrationSpec(_Spec):
    entries: list[NarrationEntry]


class LaserSpec(_Spec):
    beam_count: int = 180
    fov_deg: float = 180.0
    range_max_m: float = 30.0
    range_noise_std_m: float = 0.01
    rate_hz: float = 5.0
    mount_x_m: float = 0.0


class OdometrySpec(_Spec):
    """Odometry error per metre of travel and per radian of turn, with systematic bias.

    Noise terms are standard deviations of a random walk (per sqrt metre / sqrt radian);
    bias terms are deterministic: a scale error on distance and a heading drift per metre.
    """

    trans_noise_per_sqrt_m: float = 0.02
    rot_noise_per_sqrt_m: float = 0.01
    rot_noise_per_sqrt_rad: float = 0.02
    scale_bias: float = 0.01
    rot_bias_per_m: float = 0.003
    rate_hz: float = 20.0


class SimulatedRecipe(_Spec):
    kind: Literal["simulated"] = "simulated"
    name: str
    description: str
    mirrors: str = Field(description="which experiment of the paper it mirrors")
    world: str
    route: str
    narration: str
    laser: LaserSpec = LaserSpec()
    odometry: OdometrySpec = OdometrySpec()
    node_spacing_m: float = 2.0
    seed: int = 0
    license: str = "CC0-1.0"
    attribution: str | None = None
    speech: SpeechSpec | None = Field(default=None, description="for entries with audio")


class ConvertedRecipe(_Spec):
    kind: Literal["converted"] = "converted"
    name: str
    description: str
    mirrors: str
    log: str
    relations: str | None = None
    reference: str | None = Field(
        default=None, description="a corrected log: its poses become the true poses"
    )
    narration: str | None = None
    decimate: int = Field(default=1, ge=1, description="keep every k-th scan")
    range_max_m: float | None = Field(
        default=None,
        gt=0,
        description=("readings at or above are no return (e.g. 49.99 for ACES, which logs 50.00)"),
    )
    node_spacing_m: float = 2.0
    license: str
    attribution: str


Recipe = Annotated[SimulatedRecipe | ConvertedRecipe, Field(discriminator="kind")]


def load_spec(path: str | Path, model: Any) -> Any:
    """Read a JSON spec file into ``model`` (a pydantic class or TypeAdapter-able type)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as error:
        raise ConfigError(f"{path}: cannot read JSON ({error})") from error
    try:
        return TypeAdapter(model).validate_python(data)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ConfigError(f"{path}: {where}: {first['msg']}") from error

"""The engine's configuration: one typed tree with the paper's defaults.

Read at the edges (CLI, server) and handed down; every component can also be built in a
test from its own small part. Every run records the effective config (``model_dump()``).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    model_serializer,
    model_validator,
)

from core.errors import ConfigError


class _Section(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class MatcherSettings(_Section):
    """Correlative scan matching of two nodes' local maps (``core.mapping.scan_matching``):
    grid, field and search after Olson 2009 and Hess et al. 2016, then which matches become
    temporal edges and loop closures."""

    resolution_m: float = 0.05
    sigma_m: float = 0.10
    levels: int = Field(default=7, description="finest grid plus 6 max-pooled levels")
    angular_step_rad: float | None = Field(
        default=None, description="None: atan(resolution / the query map's max range)"
    )
    min_angular_step_rad: float = 0.002
    min_points: int = Field(default=10, description="fewer points in a local map: no match")
    max_query_points: int | None = Field(
        default=500, description="query points scored per match (voxel filter); None: all"
    )
    covariance_temperature: float = 0.02
    covariance_half_m: float = 0.3
    covariance_half_rad: float = 0.05
    covariance_points: int = 200
    temporal_window_m: float = 0.6
    temporal_window_rad: float = 0.25
    loop_window_sigmas: float = 3.0
    loop_window_min_m: float = 1.0
    loop_window_max_m: float = Field(
        default=6.0, description="distance-based candidates: a local search, as in metric SLAM"
    )
    semantic_window_max_m: float = Field(
        default=60.0,
        description=(
            "semantic candidates: searched exhaustively wherever the drift may have put them "
            "(paper 5.7), within max_loop_length_m of each other"
        ),
    )
    loop_window_min_rad: float = 0.3
    coarse_resolution_m: float = Field(
        default=0.15, description="windows over coarse_above_m: this grid first, then refined"
    )
    coarse_above_m: float = 0.8
    coarse_reject_score: float = Field(
        default=0.3, description="a coarse best below this is a miss: the fine search is skipped"
    )
    min_score: float = Field(default=0.45, description="accept a loop closure above this")
    max_free_space_violations: float = Field(
        default=0.05,
        description=(
            "reject a match putting more than this share of points in space the other map saw "
            "empty (repeated structure can score well at a wrong pose)"
        ),
    )
    free_space_clearance_m: float = 0.3
    max_loop_length_m: float = Field(
        default=10.0,
        description=(
            "loop closures join places, not far ends of a hall: longer matches are dropped"
        ),
    )
    min_temporal_score: float = Field(default=0.3, description="else use odometry alone")
    kernels: Literal["compiled", "numpy"] = Field(
        default="compiled",
        description="compiled: numba inner loops; numpy: the reference path (same results)",
    )

    @model_validator(mode="after")
    def _check_search(self) -> MatcherSettings:
        positive = ("resolution_m", "sigma_m", "min_angular_step_rad", "covariance_temperature")
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"matcher.{name} must be positive")
        query_points = self.min_points if self.max_query_points is None else self.max_query_points
        if min(self.levels, self.min_points, self.covariance_points, query_points) < 1:
            raise ConfigError("matcher: levels and point counts must be >= 1")
        if query_points < self.min_points:
            raise ConfigError("matcher.max_query_points must be >= matcher.min_points")
        if self.angular_step_rad is not None and not self.angular_step_rad > 0.0:
            raise ConfigError("matcher.angular_step_rad must be positive")
        return self


class OdometryModel(_Section):
    """Covariance of a dead-reckoned node-to-node step, per metre and per radian."""

    trans_var_per_m: float = 0.05**2
    rot_var_per_m: float = 0.032**2
    rot_var_per_rad: float = 0.02**2 * 4
    floor_var: float = 1e-4


class FrontEndSettings(_Section):
    """Scan-to-submap matching of every moving scan before it enters a node (``front_end``).

    Defaults: match after two matcher cells of travel or 3 degrees of turn (which moves a
    wall 12 m away by 0.6 m); search several times the odometry's error over such a step
    (real logs' headings slip by a few degrees between scans), and 2.5 times that for a scan
    whose best pose lies on the window's edge (CSAIL's slip up to a third of a turn), both
    under a Gaussian heading prior as wide as the narrow window; a field as wide as the
    laser noise (1-2 cm) plus the 5 cm voxels; a submap of the last 20 matched scans, about
    one node's travel; accept when at least half the scan's points fall on the submap's
    walls."""

    enabled: bool = Field(default=True, description="False: nodes from raw odometry")
    min_travel_m: float = Field(default=0.1, gt=0, description="match after this travel")
    min_turn_rad: float = Field(default=0.05, gt=0, description="or after this turn")
    window_m: float = Field(default=0.3, gt=0, description="search half-width, each axis")
    window_rad: float = Field(default=0.15, gt=0, description="search half-width in angle")
    sigma_m: float = Field(
        default=0.05, gt=0, description="likelihood-field width: laser noise plus voxel size"
    )
    widen_factor: float = Field(
        default=2.5, ge=1.0, description="a match on the window's edge is searched this much wider"
    )
    heading_sigma_rad: float | None = Field(
        default=0.15,
        gt=0,
        description="Gaussian heading prior of every match around the prediction; None: none",
    )
    submap_scans: int = Field(default=20, ge=1, description="matched scans in the submap")
    min_score: float = Field(
        default=0.5, gt=0, lt=1, description="a weaker match leaves the odometry prediction"
    )


class ProposalSettings(_Section):
    """Loop-closure proposals (paper 4.1)."""

    gamma: float = Field(default=0.2, description="distance bias of eq. 7")
    distance_samples: int = Field(default=2, description="distance-based draws per node")
    semantic_samples: int = Field(default=2, description="semantic draws per node")
    min_node_gap: int = Field(default=8, description="skip the last k nodes (odometry chain)")
    marginal_refresh_nodes: int = Field(
        default=5, ge=1, description="after a loop closure, refresh older marginals k nodes later"
    )
    mahalanobis_gate: float = Field(default=16.27, description="chi2, 3 dof, p = 0.001")
    frequent_label_penalty: float = Field(
        default=1.0,
        description="divide a label's similarity by 1 + penalty * share of "
        "nodes carrying it, so hallways propose less than gyms",
    )
    semantic: bool = True


class LabelSettings(_Section):
    """The semantic layer (paper 4.3): Dirichlet prior, propagation, allocentric language."""

    alpha0: float = 0.2
    propagated_delta: float = 0.5
    propagate_within_place: bool = True  # only near the node that heard it (propagation.py)
    propagate_through_open_space: bool = False  # also along open space crossing no wall
    anticipatory_threshold: float = 0.2
    allocentric: bool | None = Field(
        default=None,
        description="ground allocentric descriptions into the labels; False: egocentric labels "
        "only (the paper's baseline, 5.1.1); None: as proposals.semantic (set when read)",
    )


Mode = Literal["semantic", "labels", "baseline"]
MODES: tuple[Mode, ...] = ("semantic", "labels", "baseline")
# mode -> (proposals.semantic, labels.allocentric)
_SWITCHES: dict[Mode, tuple[bool, bool]] = {
    "semantic": (True, True),
    "labels": (False, True),
    "baseline": (False, False),
}


class EngineConfig(_Section):
    """Everything the engine needs; defaults follow the paper where it gives a number."""

    particles: int = Field(default=10, ge=1)
    seed: int = 0
    node_spacing_m: float | None = Field(
        default=None,
        gt=0,
        description=("None: the tour's own spacing, else 2 m (the paper used 5 m)"),
    )
    resample_threshold: float = Field(default=0.5, description="resample when N_eff < this*N")
    local_map_max_range_m: float = 12.0
    share_particle_work: bool = Field(
        default=True,
        description="resampled copies share one pose graph until their edges differ "
        "(copy-on-write): the same results with less work; False: deep copies",
    )
    matcher: MatcherSettings = MatcherSettings()
    odometry: OdometryModel = OdometryModel()
    front_end: FrontEndSettings = FrontEndSettings()
    proposals: ProposalSettings = ProposalSettings()
    labels: LabelSettings = LabelSettings()

    @property
    def mode(self) -> Mode:
        """The run this config makes, from its two switches: "semantic" (language proposes
        edges and labels the map), "labels" (language only labels the map, allocentric
        descriptions included: paper 6.2's "language influences only the semantic layer"),
        "baseline" (egocentric labels only, no language-proposed edges: paper 5.1.1)."""
        switches = (self.proposals.semantic, self.allocentric_labels)
        return next(mode for mode, pair in _SWITCHES.items() if pair == switches)

    @property
    def allocentric_labels(self) -> bool:
        """Whether allocentric descriptions are grounded into the labels."""
        allocentric = self.labels.allocentric
        return self.proposals.semantic if allocentric is None else allocentric

    @model_validator(mode="after")
    def _check_switches(self) -> EngineConfig:
        if self.proposals.semantic and not self.allocentric_labels:
            raise ConfigError(
                "proposals.semantic needs labels.allocentric: language-proposed edges come "
                "from the labels all language writes"
            )
        return self

    @model_serializer(mode="wrap")
    def _record_mode(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        # runs record their effective config: the mode is derived, but said first
        return {"mode": self.mode, **handler(self)}

    @model_validator(mode="before")
    @classmethod
    def _read_switches(cls, data: Any) -> Any:
        """Settle ``labels.allocentric`` (unset: as ``proposals.semantic``), and check a
        recorded config's ``mode`` against its switches; a recorded config written before
        ``labels.allocentric`` existed follows its mode."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        mode = data.pop("mode", None)
        proposals, labels = _as_dict(data.get("proposals")), _as_dict(data.get("labels"))
        if proposals is None or labels is None:
            return data  # not section data: the fields' own validation says what is wrong
        semantic = proposals.get("semantic", True)
        if mode is not None and mode not in _SWITCHES:
            raise ConfigError(f"mode {mode!r} is none of {', '.join(_SWITCHES)}")
        if labels.get("allocentric") is None:
            labels["allocentric"] = semantic if mode is None else _SWITCHES[mode][1]
            data["labels"] = labels
        recorded = (semantic, labels["allocentric"])
        if mode is not None and recorded != _SWITCHES[mode]:
            raise ConfigError(
                f"mode {mode!r} disagrees with proposals.semantic = {recorded[0]}, "
                f"labels.allocentric = {recorded[1]}"
            )
        return data

    def for_mode(self, mode: str) -> EngineConfig:
        """This config with the switches of ``mode`` (one of ``MODES``)."""
        if mode not in _SWITCHES:
            raise ConfigError(f"mode {mode!r} is none of {', '.join(_SWITCHES)}")
        semantic, allocentric = _SWITCHES[mode]
        return self.model_copy(
            update={
                "proposals": self.proposals.model_copy(update={"semantic": semantic}),
                "labels": self.labels.model_copy(update={"allocentric": allocentric}),
            }
        )

    def for_labels_only(self) -> EngineConfig:
        """All language into the labels, allocentric grounding included, but no
        language-proposed edges (paper 6.2: language influences only the semantic layer)."""
        return self.for_mode("labels")

    def for_baseline(self) -> EngineConfig:
        """The paper's baseline (5.1.1): no semantic proposals, egocentric labels only."""
        return self.for_mode("baseline")


def _as_dict(section: Any) -> dict[str, Any] | None:
    """A section given as a model or a mapping, as a plain dict (None: neither)."""
    if section is None:
        return {}
    if isinstance(section, BaseModel):
        return section.model_dump()
    return dict(section) if isinstance(section, dict) else None

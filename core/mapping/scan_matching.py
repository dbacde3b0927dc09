"""Correlative scan matching of local maps: Olson 2009 scoring, Hess et al. 2016 search.

The query map's points are scored against a likelihood field of the reference map; the
score of a pose is the mean field value under the query points (1 = every point on a
reference point). The search covers a window around a prior pose, discretized into the
angles prior_theta + k * angle_step and translations prior_xy + (i, j) * resolution.

``ScanMatcher.match`` finds the best pose of that window by branch and bound over a
max-pooled pyramid (``core.mapping.branch_and_bound``); ``exhaustive_match`` scores every
pose of the same window. Both return the same pose and score: ties go to the lowest
(angle, row, col) index, the order in which the exhaustive search lists poses. The
covariance follows Olson 2009 (``core.mapping.match_covariance``): the spread of poses near
the optimum weighted by exp((score - best) / temperature), plus the quantization floor.
Parameters come from ``core.config.MatcherSettings``, the matcher section of the engine's
config.

With ``heading_sigma_rad`` the search maximizes the score plus the log of a Gaussian prior
on the heading around the prior pose's, in the units that covariance uses (score /
temperature): where the scan fixes the heading (a corner, a room) the prior changes nothing;
where it does not (a round hall) the pose nearest the prediction wins, not the window's
first angle by the tie rule. The reported score is the match's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from core.config import MatcherSettings
from core.errors import SemanticMapsError
from core.mapping.branch_and_bound import Optimum, branch_and_bound
from core.mapping.local_maps import LocalMap
from core.mapping.match_covariance import match_covariance
from core.mapping.match_grids import FIELD_SCALE, LikelihoodField, all_field_sums, point_cells
from core.mapping.match_memo import MapMemo
from core.mapping.refinement import refine_pose
from core.se2 import PoseLike, as_pose, wrap_angle

REFINE_CELLS = 2.0
_NO_COVARIANCE = np.full((3, 3), np.nan)  # a coarse pass's: read-only, shared
_NO_COVARIANCE.flags.writeable = False


class ScanMatchingError(SemanticMapsError):
    """Scan matching cannot run: empty or degenerate maps, or an invalid window."""


@dataclass(frozen=True)
class MatchResult:
    """pose: T_ref_query (x, y, theta); score in [0, 1]; covariance (3, 3) of the pose."""

    pose: np.ndarray
    score: float
    covariance: np.ndarray
    evaluated: int
    accepted: bool
    angular_step_rad: float


@dataclass(frozen=True)
class _Window:
    """The discretized search: angles (n_a,) rad, half sizes in cells, prior pose."""

    thetas: np.ndarray
    half_rc: tuple[int, int]
    t_xy: np.ndarray
    angle_step: float
    prior_theta: float

    def pose(self, angle: int, row: int, col: int, resolution_m: float) -> np.ndarray:
        x = self.t_xy[0] + (col - self.half_rc[1]) * resolution_m
        y = self.t_xy[1] + (row - self.half_rc[0]) * resolution_m
        return np.array([x, y, wrap_angle(self.thetas[angle])])


class ScanMatcher:
    """Matches local maps; stateless apart from its configuration."""

    def __init__(self, config: MatcherSettings | None = None, memo_size: int = 256) -> None:
        self.config = MatcherSettings() if config is None else config
        self._memo = MapMemo(self.config, memo_size)

    def match(
        self,
        reference: LocalMap,
        query: LocalMap,
        prior: PoseLike,
        window: tuple[float, float, float],
        heading_sigma_rad: float | None = None,
        with_covariance: bool = True,
        floor_score: float | None = None,
    ) -> MatchResult:
        """Best T_ref_query within prior +- window (half_x_m, half_y_m, half_theta_rad),
        under a Gaussian heading prior of ``heading_sigma_rad`` when given; NaN covariance
        without ``with_covariance`` (a coarse pass that only seeds a finer search). Given
        ``floor_score``, a best pose below it may be any pose below it (a caller that reads
        only a miss's score: the compiled search stops once no pose can reach it)."""
        field, search, points = _prepare(reference, query, prior, window, self.config, self._memo)
        compiled = self.config.kernels == "compiled"
        rows, cols = point_cells(field, points, search.thetas, search.t_xy, compiled)
        penalty = _heading_penalty(search, len(points), heading_sigma_rad, self.config)
        found = branch_and_bound(
            field,
            rows,
            cols,
            search.half_rc,
            self.config.levels - 1,
            penalty,
            compiled,
            lambda top: self._memo.levels(reference, top),
            floor=_floor_sum(floor_score, len(points), penalty),
        )
        found = found._replace(best_sum=found.best_sum + int(penalty[found.angle]))
        return _result(field, points, search, found, self.config, with_covariance)

    def refine(self, reference: LocalMap, query: LocalMap, result: MatchResult) -> MatchResult:
        """``result`` with its pose polished between grid cells (``core.mapping.refinement``):
        within ``REFINE_CELLS`` cells and angle steps of the grid's optimum (whose angle can
        be a step or two off where translation and rotation trade); score and covariance
        stay the grid's."""
        pose = refine_pose(
            self._memo.field(reference),
            self._memo.points(query),
            np.asarray(result.pose, dtype=float),
            (REFINE_CELLS * self.config.resolution_m, REFINE_CELLS * result.angular_step_rad),
        )
        pose.flags.writeable = False
        return replace(result, pose=pose)

    def with_covariance(
        self, reference: LocalMap, query: LocalMap, result: MatchResult
    ) -> MatchResult:
        """``result``, from ``match`` without its covariance, with the covariance ``match``
        would have given it: a caller that may discard the match (too low a score, an
        optimum on the window's edge) computes it only for the matches it keeps."""
        covariance = match_covariance(
            self._memo.field(reference),
            self._memo.points(query),
            result.pose,
            result.angular_step_rad,
            self.config,
        )
        covariance.flags.writeable = False
        return MatchResult(
            result.pose,
            result.score,
            covariance,
            result.evaluated,
            result.accepted,
            result.angular_step_rad,
        )

    def can_match(self, reference: LocalMap, query: LocalMap) -> bool:
        """Whether both maps have enough points to match (outdoors they may have none)."""
        needed = self.config.min_points
        return len(reference) >= needed and len(query) >= needed and query.max_range_m > 0

    def exhaustive_match(
        self,
        reference: LocalMap,
        query: LocalMap,
        prior: PoseLike,
        window: tuple[float, float, float],
        heading_sigma_rad: float | None = None,
    ) -> MatchResult:
        """The same search as ``match``, scoring every pose (slow; the reference)."""
        return exhaustive_match(reference, query, prior, window, self.config, heading_sigma_rad)


def exhaustive_match(
    reference: LocalMap,
    query: LocalMap,
    prior: PoseLike,
    window: tuple[float, float, float],
    config: MatcherSettings | None = None,
    heading_sigma_rad: float | None = None,
) -> MatchResult:
    """Score every pose of the discretized window with plain bounds-checked lookups."""
    config = MatcherSettings() if config is None else config
    field, search, points = _prepare(reference, query, prior, window, config)
    rows, cols = point_cells(field, points, search.thetas, search.t_xy)
    (half_r, half_c) = search.half_rc
    grid_r, grid_c = np.meshgrid(
        np.arange(-half_r, half_r + 1), np.arange(-half_c, half_c + 1), indexing="ij"
    )
    offsets_rc = np.stack([grid_r.ravel(), grid_c.ravel()], axis=1)
    sums = all_field_sums(field, rows, cols, offsets_rc, config.kernels == "compiled")
    penalty = _heading_penalty(search, len(points), heading_sigma_rad, config)
    best = int(np.argmax(sums - penalty[:, None]))  # first maximum: lowest (angle, row, col)
    angle, cell = divmod(best, len(offsets_rc))
    row, col = divmod(cell, 2 * half_c + 1)
    found = Optimum(angle, row, col, int(sums.flat[best]), sums.size)
    return _result(field, points, search, found, config)


def _prepare(
    reference: LocalMap,
    query: LocalMap,
    prior: PoseLike,
    window: tuple[float, float, float],
    config: MatcherSettings,
    memo: MapMemo | None = None,
) -> tuple[LikelihoodField, _Window, np.ndarray]:
    """The reference's field, the discretized window and the query points to score."""
    for name, local_map in (("reference", reference), ("query", query)):
        if len(local_map) < config.min_points:
            raise ScanMatchingError(
                f"{name} local map has {len(local_map)} points; scan "
                f"matching needs at least {config.min_points}"
            )
    half_x, half_y, half_theta = (float(v) for v in window)
    finite = math.isfinite(half_x) and math.isfinite(half_y) and math.isfinite(half_theta)
    if min(half_x, half_y, half_theta) < 0.0 or not finite:
        raise ScanMatchingError(f"search window half sizes must be finite and >= 0: {window}")
    if config.angular_step_rad is None and query.max_range_m <= 0.0:
        raise ScanMatchingError("query points all lie at the origin: no angular resolution")
    prior_pose = as_pose(prior)
    step = config.angular_step_rad or max(
        config.min_angular_step_rad, math.atan(config.resolution_m / query.max_range_m)
    )
    memo = memo or MapMemo(config)
    field = memo.field(reference)
    half_cells = (
        int(half_y / config.resolution_m + 1e-9),
        int(half_x / config.resolution_m + 1e-9),
    )
    thetas = _angles(prior_pose[2], half_theta, step)
    search = _Window(thetas, half_cells, prior_pose[:2], step, float(prior_pose[2]))
    return field, search, memo.points(query)


def _heading_penalty(
    search: _Window, n_points: int, sigma_rad: float | None, config: MatcherSettings
) -> np.ndarray:
    """Per angle of the window, -log of the heading prior in field-sum units (integers):
    temperature * (d_theta / sigma)^2 / 2 in score units, times the best possible sum."""
    if sigma_rad is None:
        return np.zeros(len(search.thetas), dtype=np.int64)
    if not sigma_rad > 0.0:
        raise ScanMatchingError(f"heading prior sigma must be positive: {sigma_rad}")
    d_theta = search.thetas - search.prior_theta
    per_score = config.covariance_temperature * (d_theta / sigma_rad) ** 2 / 2.0
    return np.round(per_score * FIELD_SCALE * n_points).astype(np.int64)


def _floor_sum(score: float | None, n_points: int, penalty: np.ndarray) -> int | None:
    """The penalized field sum below which no pose can score ``score`` (one unit of
    margin for the score's float division)."""
    if score is None:
        return None
    return math.floor(score * FIELD_SCALE * n_points) - 1 - int(penalty.max(initial=0))


def _angles(center_rad: float, half_rad: float, step_rad: float) -> np.ndarray:
    """center + k * step for |k * step| <= half, keeping one of two angles a turn apart."""
    n = int(half_rad / step_rad + 1e-9)
    k = np.arange(-n, n + 1)
    if not (-n * step_rad >= -math.pi and n * step_rad < math.pi):  # k * step rises with k
        k = k[(k * step_rad >= -math.pi) & (k * step_rad < math.pi)]
    return center_rad + k * step_rad


def _result(
    field: LikelihoodField,
    points_query: np.ndarray,
    search: _Window,
    found: Optimum,
    config: MatcherSettings,
    with_covariance: bool = True,
) -> MatchResult:
    pose = search.pose(found.angle, found.row, found.col, config.resolution_m)
    score = found.best_sum / (FIELD_SCALE * len(points_query))
    covariance = (
        match_covariance(field, points_query, pose, search.angle_step, config)
        if with_covariance
        else _NO_COVARIANCE
    )
    pose.flags.writeable = False
    covariance.flags.writeable = False
    return MatchResult(
        pose,
        float(score),
        covariance,
        int(found.evaluated),
        bool(score >= config.min_score),
        search.angle_step,
    )

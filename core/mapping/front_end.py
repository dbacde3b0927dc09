"""The front end: each moving scan matched against a submap of the recent corrected scans.

Sensor processing shared by every particle (DESIGN.md "Front end"; the local SLAM of
Cartographer, Hector and KISS-ICP). Odometry predicts each scan's pose; once the robot has
moved ``min_travel_m`` or turned ``min_turn_rad`` since the last matched scan (a motion
filter), the project's correlative matcher searches a small window around the prediction
against a local map of the last ``submap_scans`` matched scans. The match, fused with the
odometry prediction by their covariances (so a corridor's unconstrained axis keeps the
odometry), replaces the prediction and the scan joins the submap. Nodes take their poses and
local maps from this corrected trajectory. A best pose on the window's edge says the optimum
may lie outside it (on MIT CSAIL, whose odometry loses up to a third of a turn, 49 of 1,824
matches ended on the 8.6 degree edge): that scan is searched again ``widen_factor`` times
wider, so the window stays small for the scans that need no more. Both searches have a
Gaussian heading prior (``heading_sigma_rad``) so that far headings must earn their place:
where a scan scores alike at many headings (a round hall) the search would otherwise take
whichever one quantization favours (on ACES, one seed of three then ended at 0.22 m
relation error instead of 0.076 m). The grid optimum is not polished between cells here
(``core.mapping.refinement``, as loop closures are): on the ACES prefix of the tests that
took the relations' rotation error from 0.65 to 0.92 degrees. A rejected match (too low a
score) leaves the scan at its odometry prediction and out of the submap, unless several in
a row were rejected: a scan placed by a bad prediction would pull every later match after
it (on MIT CSAIL one such scan turned the rest of the trajectory by 17 degrees). The front
end also keeps the tangent covariance of the trajectory since the last ``start_segment``
(a node's start), for temporal edges.
"""

from __future__ import annotations

import logging
from collections import deque
from typing import Protocol

import numpy as np

from core.config import FrontEndSettings, MatcherSettings, OdometryModel
from core.mapping.covariances import chained, odometry_covariance, to_tangent
from core.mapping.local_maps import LocalMap, voxel_keys, voxel_union
from core.mapping.scan_matching import MatchResult, ScanMatcher
from core.mapping.warmup import warm
from core.se2 import between, compose, transform_points, wrap_angle

logger = logging.getLogger(__name__)

# A scan whose match is rejected keeps the odometry prediction but stays out of the submap
# until this many in a row were rejected (new ground, not a bad prediction). Inserted at a
# wrong pose, it pulls the next scans' matches after it: on MIT CSAIL one rejected scan
# predicted by odometry 10 degrees off turned the rest of the trajectory by 17 degrees.
REJECTED_BEFORE_INSERT = 3
_IDENTITY = np.eye(3)
_IDENTITY.flags.writeable = False


class PoseSource(Protocol):
    """Where a scan's pose comes from: raw odometry, or odometry corrected by matching."""

    def correct(self, odom: np.ndarray, points_base: np.ndarray) -> np.ndarray:
        """The pose (x, y, theta) of the scan taken at odometry pose ``odom``."""
        ...

    def start_segment(self) -> None:
        """Begin a new trajectory segment (a node starts at the last corrected scan)."""
        ...

    def segment_covariance(self) -> np.ndarray | None:
        """Tangent covariance of the last scan's pose relative to the segment's start;
        None when the source has no model of its own (temporal edges use odometry's)."""
        ...


class NoFrontEnd:
    """The null front end: scans are placed by raw odometry, as without a front end."""

    def correct(self, odom: np.ndarray, points_base: np.ndarray) -> np.ndarray:
        """The odometry pose itself."""
        return odom

    def start_segment(self) -> None:
        """Nothing to track."""

    def segment_covariance(self) -> np.ndarray | None:
        """No model of its own."""
        return None


class FrontEnd:
    """Scan-to-submap matching with a motion filter; one instance per engine (all particles)."""

    def __init__(
        self, settings: FrontEndSettings, matcher: MatcherSettings, odometry: OdometryModel
    ) -> None:
        self.settings = settings
        self.odometry = odometry
        self.matcher = ScanMatcher(
            matcher.model_copy(update={"sigma_m": settings.sigma_m, "min_score": 0.0}),
            memo_size=2,
        )
        warm(self.matcher.config)  # compiled kernels ready before the first node
        # the submap's scans in the front end's frame, each with its voxels (kept: each scan
        # is in ``submap_scans`` unions)
        self._submap: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=settings.submap_scans)
        self._reference: LocalMap | None = None
        self._pose: np.ndarray | None = None  # corrected pose of the last scan
        self._odom = np.zeros(3)  # its odometry pose
        self._matched_pose = np.zeros(3)  # corrected pose of the last matched scan
        self._matched_odom = np.zeros(3)
        self._segment_at_match = np.zeros((3, 3))  # segment covariance at that scan
        self.matched = 0
        self.rejected = 0
        self._rejected_run = 0  # consecutive rejected matches
        self.widened = 0

    def correct(self, odom: np.ndarray, points_base: np.ndarray) -> np.ndarray:
        """The corrected pose of one scan (x, y, theta) from its odometry pose and returns."""
        if self._pose is None:
            self._pose = np.asarray(odom, dtype=float)
            self._odom = self._pose
            self._accept(self._pose, points_base, np.zeros((3, 3)))
            return self._pose
        since_match = between(self._matched_odom, odom)
        self._pose = compose(self._matched_pose, since_match)
        self._odom = np.asarray(odom, dtype=float)
        moved = np.hypot(since_match[0], since_match[1]) >= self.settings.min_travel_m
        if moved or abs(since_match[2]) >= self.settings.min_turn_rad:
            self._match(since_match, points_base)
        return self._pose

    def start_segment(self) -> None:
        """A node starts at the last scan: covariances count from its pose."""
        if self._pose is None:
            return
        self._segment_at_match = np.zeros((3, 3))
        self._matched_pose, self._matched_odom = self._pose, self._odom

    def segment_covariance(self) -> np.ndarray | None:
        """Tangent covariance of the last scan relative to the segment's start."""
        since_match = between(self._matched_odom, self._odom)
        return chained(
            self._segment_at_match, since_match, odometry_covariance(since_match, self.odometry)
        )

    def submap_points(self) -> np.ndarray:
        """The submap's points (n, 2) in the front end's frame (empty before any scan)."""
        return np.zeros((0, 2)) if self._reference is None else self._reference.points_node

    def _match(self, since_match: np.ndarray, points_base: np.ndarray) -> None:
        """Match the scan at the predicted pose; fuse, then take it into the submap."""
        assert self._pose is not None and self._reference is not None
        predicted_cov = odometry_covariance(since_match, self.odometry)
        query = LocalMap(points_base)
        if not self.matcher.can_match(self._reference, query):
            self._reject(points_base, predicted_cov)
            return
        s = self.settings
        window = (s.window_m, s.window_m, s.window_rad)
        # covariances only for the match kept: not for a rejected one, nor one widened
        result = self._search(query, window)
        innovation = between(self._pose, result.pose)
        if s.widen_factor > 1.0 and _on_edge(innovation, window):
            k = s.widen_factor
            result = self._search(query, (window[0] * k, window[1] * k, window[2] * k))
            innovation = between(self._pose, result.pose)
            self.widened += 1
        if result.score < s.min_score:
            self._reject(points_base, predicted_cov)
            return
        result = self.matcher.with_covariance(self._reference, query, result)
        self.matched += 1
        self._rejected_run = 0
        # the match in the predicted pose's tangent space, fused with the odometry prior
        match_cov = to_tangent(result.covariance, float(self._pose[2]))
        gain = predicted_cov @ np.linalg.inv(predicted_cov + match_cov)
        fused_cov = (_IDENTITY - gain) @ predicted_cov
        step = gain @ innovation
        step[2] = wrap_angle(step[2])
        self._accept(compose(self._pose, step), points_base, fused_cov)

    def _search(self, query: LocalMap, window: tuple[float, float, float]) -> MatchResult:
        assert self._pose is not None and self._reference is not None
        sigma = self.settings.heading_sigma_rad
        return self.matcher.match(self._reference, query, self._pose, window, sigma, False)

    def _reject(self, points_base: np.ndarray, predicted_cov: np.ndarray) -> None:
        """A scan the submap does not confirm: the prediction stands; the scan joins the
        submap only after ``REJECTED_BEFORE_INSERT`` rejections in a row, else the next scan
        is matched again from the last matched one."""
        assert self._pose is not None
        self.rejected += 1
        self._rejected_run += 1
        if self._rejected_run >= REJECTED_BEFORE_INSERT:
            self._accept(self._pose, points_base, predicted_cov)

    def _accept(self, pose: np.ndarray, points_base: np.ndarray, step_cov: np.ndarray) -> None:
        since_match = between(self._matched_pose, pose)
        self._segment_at_match = chained(self._segment_at_match, since_match, step_cov)
        self._pose = self._matched_pose = pose
        self._matched_odom = self._odom
        placed = transform_points(points_base, pose)
        self._submap.append((placed, voxel_keys(placed, self.matcher.config.resolution_m)))
        self._reference = LocalMap(voxel_union(self._submap))


def _on_edge(offset: np.ndarray, window: tuple[float, float, float]) -> bool:
    """Whether a match's offset from the prediction lies on its window's boundary (within a
    tenth of the window): the optimum may lie outside it."""
    return any(abs(v) >= 0.9 * w for v, w in zip(offset.tolist(), window))

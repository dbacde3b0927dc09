"""Turning proposed edges into measurements: scan matching, then a Mahalanobis gate.

A candidate edge old–new is matched with the particle's relative-pose distribution as the
prior: the search window is a few sigmas of it (wide when drift is large). A match is
kept when its score is high enough and the matched transform is plausible under the
distribution (eq. 22's Gaussian). Results are cached by pair, prior and window, so
particles that share a topology share the work.

What is matched is two submaps, not two single local maps: the old node's map joined with
its neighbours' on each side, and the new node's with the ones before it, each placed by
the front end's trajectory (sensor processing, the same for every particle). A revisit
seldom passes the same spot at the same heading; a single node's map then shares too
little with the new one (on real 180 degree scans, across a turn) to reach ``min_score``,
and the neighbours add the walls seen just before and after. The free-space check stays
on the two nodes' own maps: their seen area is a star around each node's origin. A match
that may be accepted is polished between grid cells (``core.mapping.refinement``), and so
is a temporal edge's.

Frames: ``T_old_new`` is the new node's pose in the old node's frame. GTSAM covariances
live in the tangent space at T_old_new (translation in the new node's frame); windows,
matcher covariances and gating use the old node's frame; ``to_reference`` converts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.config import MatcherSettings
from core.mapping.covariances import to_reference, to_tangent
from core.mapping.gaussian_kernels import gaussian_terms, mahalanobis2
from core.mapping.local_maps import LocalMap, merged_map
from core.mapping.map_consistency import SeenSpace, seen_space, violation_share
from core.mapping.nodes import Node
from core.mapping.pose_graph import Constraint, PoseGraph
from core.mapping.proposals import Candidate
from core.mapping.recent_memo import RecentMemo
from core.mapping.scan_matching import MatchResult, ScanMatcher
from core.se2 import between, wrap_angle

# Loop closures match submaps: a node's local map joined with this many neighbours on
# each side (the new node: those before it), placed by the front end's trajectory; 0:
# single local maps. On ACES (seeds 0/1/2) one neighbour took the accepted closures from
# 10/11/10 to 17/15/20 and the relation error from 0.064/0.071/0.076 to 0.062/0.051/0.051 m.
SUBMAP_NEIGHBOURS = 1
SUBMAP_MEMO = 512  # submaps kept (old and new roles of the most recent nodes)
# Seen spaces kept (about 0.2 MB each on offices: a free mask and a distance grid); without a
# bound an hour's tour would keep one per node it ever verified. A dropped one is recomputed.
SEEN_MEMO = 512


@dataclass(frozen=True)
class Measurement:
    """A verified edge: T_old_new with its reference-frame covariance and match score."""

    candidate: Candidate
    T_old_new: np.ndarray
    covariance_ref: np.ndarray
    score: float
    mahalanobis2: float

    def constraint(self) -> Constraint:
        tangent = to_tangent(self.covariance_ref, float(self.T_old_new[2]))
        return Constraint(self.candidate.old, self.candidate.new, self.T_old_new, tangent)


def log_likelihood(graph: PoseGraph, measurement: Measurement) -> float:
    """log N(z; predicted T_old_new, Σ_pred + Σ_z) under one particle's poses (eq. 22)."""
    mean, covariance = graph.relative(measurement.candidate.old, measurement.candidate.new)
    innovation = measurement.T_old_new - mean
    innovation[2] = wrap_angle(innovation[2])
    combined = to_reference(covariance, float(mean[2])) + measurement.covariance_ref
    quadratic, log_det, regular = gaussian_terms(innovation, combined)  # numpy's floats
    if not regular:  # numpy's path: a singular covariance raises there
        sign, log_det = np.linalg.slogdet(2 * math.pi * combined)
        quadratic = innovation @ np.linalg.solve(combined, innovation)
    return float(-0.5 * (quadratic + log_det))


class LoopClosureVerifier:
    """Scan-matches candidates and gates them; caches matches shared across particles."""

    def __init__(
        self,
        matcher: ScanMatcher,
        settings: MatcherSettings,
        gate: float,
        submap_neighbours: int = SUBMAP_NEIGHBOURS,
    ) -> None:
        self.matcher = matcher
        coarse_m = settings.coarse_resolution_m
        coarse = {"resolution_m": coarse_m, "sigma_m": 2 * coarse_m, "max_query_points": 300}
        self.coarse = ScanMatcher(matcher.config.model_copy(update=coarse))
        self.settings = settings
        self.gate = gate
        self.submap_neighbours = submap_neighbours
        self._cache: dict[tuple, MatchResult] = {}
        self._seen: RecentMemo[int, SeenSpace] = RecentMemo(SEEN_MEMO)
        self._violations: RecentMemo[tuple[int, int, bytes], float] = RecentMemo(4096)
        self._submaps: dict[tuple[int, bool], LocalMap] = {}
        # accepted T_old_new by (old, new), the best-scoring of any particle: what the
        # evaluation checks against a reference (a particle's estimate also moves with
        # every other edge)
        self.measured: dict[tuple[int, int], tuple[np.ndarray, float]] = {}
        self.matches_run = 0

    def window(self, covariance_ref: np.ndarray, limit_m: float) -> tuple[float, float, float]:
        """Half-widths (x m, y m, theta rad): ``loop_window_sigmas`` sigmas, clamped."""
        s = self.settings
        k, low = s.loop_window_sigmas, s.loop_window_min_m
        high = max(limit_m, low)
        var_x, var_y, var_theta = covariance_ref.diagonal().tolist()
        # np.clip's min(max(...)) on floats: the same values, NaN included
        half_x = min(max(k * math.sqrt(var_x), low), high)
        half_y = min(max(k * math.sqrt(var_y), low), high)
        half_theta = min(max(k * math.sqrt(var_theta), s.loop_window_min_rad), math.pi)
        return half_x, half_y, half_theta

    def verify(
        self, candidate: Candidate, graph: PoseGraph, nodes: list[Node]
    ) -> Measurement | None:
        """The measurement for a candidate edge, or None when matching or gating rejects it."""
        old, new = nodes[candidate.old], nodes[candidate.new]
        if not self.matcher.can_match(old.local_map, new.local_map) or self._out_of_reach(
            candidate, graph
        ):
            return None
        mean, covariance = graph.relative(candidate.old, candidate.new)
        predicted_ref = to_reference(covariance, float(mean[2]))
        region = self.search_region(mean, self.window(predicted_ref, self._limit(candidate)))
        if region is None:
            return None
        result = self._match(
            self._submap(nodes, old.id, True),
            self._submap(nodes, new.id, False),
            (old.id, new.id),
            *region,
        )
        s = self.settings
        if result.score < s.min_score or np.hypot(*result.pose[:2]) > s.max_loop_length_m:
            return None
        # the gate first: either rejects alone, and it is a 3x3 solve, the check two lookups
        pose = np.asarray(result.pose, dtype=float)
        innovation = pose - mean
        innovation[2] = wrap_angle(innovation[2])
        combined = predicted_ref + result.covariance
        distance2, regular = mahalanobis2(innovation, combined)  # numpy's floats
        if regular and distance2 > self.gate:
            return None
        if self.violations(old, new, result.pose) > s.max_free_space_violations:
            return None
        if not regular:  # numpy's solve (which raises where singular), as before the check
            distance2 = float(innovation @ np.linalg.solve(combined, innovation))
            if distance2 > self.gate:
                return None
        pair = (candidate.old, candidate.new)
        if pair not in self.measured or result.score > self.measured[pair][1]:
            self.measured[pair] = (pose, result.score)
        return Measurement(candidate, pose, result.covariance, result.score, distance2)

    def violations(self, old: Node, new: Node, T_old_new: np.ndarray) -> float:
        """Share of either map's points in space the other saw empty (``map_consistency``);
        once per pair and pose (particles sharing a cached match ask again)."""
        key = (old.id, new.id, np.asarray(T_old_new, dtype=float).tobytes())
        if key not in self._violations:
            self._violations[key] = violation_share(
                self._seen_space(old),
                self._seen_space(new),
                old.local_map,
                new.local_map,
                T_old_new,
                self.settings.free_space_clearance_m,
            )
        return self._violations[key]

    def _seen_space(self, node: Node) -> SeenSpace:
        """The node's seen space, kept while it is among the ``SEEN_MEMO`` newest."""
        known = self._seen.get(node.id)
        if known is None:
            known = self._seen[node.id] = seen_space(node.local_map)
        return known

    def _out_of_reach(self, candidate: Candidate, graph: PoseGraph) -> bool:
        """Whether even the widest window about the mean misses the reach box (search_region
        would be None whatever the covariance, which is then not computed)."""
        s, mean = self.settings, between(graph.pose(candidate.old), graph.pose(candidate.new))
        widest = max(self._limit(candidate), s.loop_window_min_m)
        x, y = mean[:2].tolist()
        return abs(x) - widest > s.max_loop_length_m + 1e-6 or (
            abs(y) - widest > s.max_loop_length_m + 1e-6
        )

    def _limit(self, candidate: Candidate) -> float:
        """How far from the prior the search may go: a few metres for metric candidates; for
        semantic ones as far as the drift may be (the search region bounds it anyway)."""
        if candidate.kind == "metric":
            return self.settings.loop_window_max_m
        return self.settings.semantic_window_max_m

    def search_region(
        self, prior: np.ndarray, window: tuple[float, float, float]
    ) -> tuple[np.ndarray, tuple[float, float, float]] | None:
        """(centre, half-widths) of the box prior ± window cut to |x|, |y| <= the longest
        loop closure accepted: the two places must be near each other, wherever the drifted
        prior puts them. None when the two boxes do not meet."""
        reach = self.settings.max_loop_length_m
        x, y, theta = np.asarray(prior, dtype=float)[:3].tolist()
        # numpy's maximum and minimum on floats (a NaN propagates, as in Python's max/min
        # with the NaN first): the same values as the array expressions
        low_x, low_y = max(x - window[0], -reach), max(y - window[1], -reach)
        high_x, high_y = min(x + window[0], reach), min(y + window[1], reach)
        if low_x > high_x or low_y > high_y:
            return None
        centre = np.array([(low_x + high_x) / 2, (low_y + high_y) / 2, theta])
        return centre, ((high_x - low_x) / 2, (high_y - low_y) / 2, window[2])

    def _submap(self, nodes: list[Node], k: int, as_old: bool) -> LocalMap:
        """Node k's local map joined with its neighbours' (``submap_neighbours`` on each
        side; as the new node, only those before it), placed by the front end's trajectory.
        A single node's map overlaps a revisit only where the two passes saw the same walls
        from nearly the same place; its neighbours add what the robot saw just before and
        after, which is shared by every particle (front-end poses are not a particle's)."""
        span = self.submap_neighbours
        if span == 0:
            return nodes[k].local_map
        key = (k, as_old)
        if key not in self._submaps:
            last = min(k + span, len(nodes) - 1) if as_old else k
            members = nodes[max(k - span, 0) : last + 1]
            T_centre = nodes[k].T_odom_node
            self._submaps[key] = merged_map(
                [m.local_map for m in members], [between(T_centre, m.T_odom_node) for m in members]
            )
            while len(self._submaps) > SUBMAP_MEMO:
                self._submaps.pop(next(iter(self._submaps)))
        return self._submaps[key]

    def _match(
        self,
        old: LocalMap,
        new: LocalMap,
        pair: tuple[int, int],
        prior: np.ndarray,
        window: tuple[float, float, float],
    ) -> MatchResult:
        # coarse keys: particles whose priors differ by centimetres search the same poses
        x, y, theta = prior.tolist()
        key = (  # round() is np.round's half to even
            *pair,
            round(x / 0.25),
            round(y / 0.25),
            round(theta / 0.05),
            round(window[0] / 0.5),
            round(window[1] / 0.5),
            round(window[2] / 0.1),
        )
        if key not in self._cache:
            found = self._search(old, new, prior, window)
            if found.score >= self.settings.min_score:  # polished between cells
                found = self.matcher.refine(old, new, found)
            self._cache[key] = found
            self.matches_run += 1
        return self._cache[key]

    def _search(
        self, old: LocalMap, new: LocalMap, prior: np.ndarray, window: tuple[float, float, float]
    ) -> MatchResult:
        """Wide windows: a coarse grid first (a clear miss stops there), then the fine grid
        around its best pose. ``verify`` reads only a miss's score, so each search may stop
        once no pose can reach a match (``floor_score``: misses, most searches here, cost
        about half), and the fine grid's covariance is computed for a match only."""
        s = self.settings
        if max(window[:2]) <= s.coarse_above_m:
            return self._fine(old, new, prior, window)
        # the coarse pose only seeds the fine search: no covariance, unless it is the answer
        floor = min(s.min_score, s.coarse_reject_score)
        coarse = self.coarse.match(
            old, new, prior, window, with_covariance=False, floor_score=floor
        )
        if coarse.score < s.coarse_reject_score:
            if coarse.score < s.min_score:
                return coarse  # a miss: verify reads only its score
            return self.coarse.match(old, new, prior, window)
        step = 2 * s.coarse_resolution_m
        return self._fine(
            old, new, coarse.pose, (step, step, max(2 * coarse.angular_step_rad, 0.02))
        )

    def _fine(
        self, old: LocalMap, new: LocalMap, prior: np.ndarray, window: tuple[float, float, float]
    ) -> MatchResult:
        """The fine grid's best pose with its covariance; a miss (below ``min_score``) is
        any pose below it, without one."""
        min_score = self.settings.min_score
        found = self.matcher.match(
            old, new, prior, window, with_covariance=False, floor_score=min_score
        )
        return self.matcher.with_covariance(old, new, found) if found.score >= min_score else found

"""Memos of the scan matcher's per-map work: likelihood fields and scored point sets.

Local maps are immutable and a node is matched many times (its temporal edge, loop
candidates, every particle), so a map's field and its downsampled query points are made
once and kept by the map's identity, the least recently used dropped first. Pyramids are
bounded by their bytes (``LEVELS_BYTES``) as well as the memo's count. Most maps are searched once:
on killian_court (10 particles) the three matchers' memos had 13,335 pyramid requests,
9,937 of them the first for their map and top level; a FIFO of 24 made 10,116 pyramids,
this memo 9,990 (the same results: a pyramid depends only on its map and top level).
The front end's memo keeps two of each: its submap changes at every scan, and a new pyramid
written over a recently freed one (in cache) took 0.15 ms on offices, over one of 32 MB of
pyramids kept for nothing 0.26 ms.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

from core.config import MatcherSettings
from core.mapping.local_maps import LocalMap, occupied_voxels, voxel_downsample
from core.mapping.match_grids import LikelihoodField, likelihood_field, pooled_levels

LEVELS_BYTES = 32 << 20  # pyramids kept: at most this many bytes (a few hundred kB each)

_T = TypeVar("_T")


class MapMemo:
    """Fields and scored point sets of recent local maps, by identity: local maps are
    immutable, and a node is matched many times (temporal edge, candidates, particles)."""

    def __init__(
        self, config: MatcherSettings, size: int = 256, levels_bytes: int = LEVELS_BYTES
    ) -> None:
        self.config = config
        self.size = size
        self._fields: dict[int, tuple[np.ndarray, LikelihoodField]] = {}
        self._points: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        # pyramids are (levels x field) large: kept by bytes, by (map, top level)
        self._levels: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self.levels_bytes = levels_bytes
        self._levels_used = 0  # bytes of the pyramids kept
        self.levels_made = 0  # pyramids computed so far (a benchmark reads it)

    def field(self, local_map: LocalMap) -> LikelihoodField:
        return self._get(
            self._fields,
            local_map,
            lambda points: likelihood_field(
                points,
                self.config.resolution_m,
                self.config.sigma_m,
                self.config.kernels == "compiled",
            ),
        )

    def levels(self, local_map: LocalMap, top: int) -> np.ndarray:
        """The compiled search's pyramid of the map's field up to ``top``
        (``match_grids.pooled_levels``), kept for later searches of this reference."""
        key = (id(local_map.points_node), top)
        hit = self._levels.pop(key, None)
        if hit is not None and hit[0] is not local_map.points_node:  # an id reused
            self._levels_used -= hit[1].nbytes
            hit = None
        if hit is None:
            hit = (local_map.points_node, pooled_levels(self.field(local_map), top))
            self.levels_made += 1
            self._levels_used += hit[1].nbytes
            while self._levels and (
                self._levels_used > self.levels_bytes or len(self._levels) >= self.size
            ):
                self._levels_used -= self._levels.pop(next(iter(self._levels)))[1].nbytes
        self._levels[key] = hit  # (re)inserted last: the most recently used
        return hit[1]

    def points(self, local_map: LocalMap) -> np.ndarray:
        return self._get(
            self._points, local_map, lambda points: matching_points(points, self.config)
        )

    def _get(
        self,
        memo: dict[int, tuple[np.ndarray, _T]],
        local_map: LocalMap,
        make: Callable[[np.ndarray], _T],
    ) -> _T:
        key = id(local_map.points_node)
        hit = memo.pop(key, None)
        if hit is None or hit[0] is not local_map.points_node:
            if len(memo) >= self.size:
                memo.pop(next(iter(memo)))
            hit = (local_map.points_node, make(local_map.points_node))
        memo[key] = hit  # (re)inserted last: the most recently used
        return hit[1]


def matching_points(points_query: np.ndarray, config: MatcherSettings) -> np.ndarray:
    """At most max_query_points query points: voxel-downsample with growing voxels
    (an adaptive voxel filter, as Hess et al. use), so far walls are not favoured. The
    first voxel of resolution * 1.25^k that leaves few enough is found by counting the
    occupied voxels (about five sizes a map), and only its centroids are computed."""
    limit, voxel_m = config.max_query_points, config.resolution_m
    if limit is None or len(points_query) <= limit:
        return points_query
    while occupied_voxels(points_query, voxel_m) > limit:
        voxel_m *= 1.25
    return voxel_downsample(points_query, voxel_m)

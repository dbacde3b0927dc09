"""Memos of the scan matcher's per-map work: likelihood fields and scored point sets.

Local maps are immutable and a node is matched many times (its temporal edge, loop
candidates, every particle), so a map's field and its downsampled query points are made
once and kept by the map's identity, the oldest dropped first.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

from core.config import MatcherSettings
from core.mapping.local_maps import LocalMap, voxel_downsample
from core.mapping.match_grids import LikelihoodField, likelihood_field, pooled_levels

_LEVELS_KEPT = 24

_T = TypeVar("_T")


class MapMemo:
    """Fields and scored point sets of recent local maps, by identity: local maps are
    immutable, and a node is matched many times (temporal edge, candidates, particles)."""

    def __init__(self, config: MatcherSettings, size: int = 256) -> None:
        self.config = config
        self.size = size
        self._fields: dict[int, tuple[np.ndarray, LikelihoodField]] = {}
        self._points: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        # pyramids are (levels x field) large: fewer kept, by (map, top level)
        self._levels: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self.levels_size = max(1, min(size, _LEVELS_KEPT))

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
        hit = self._levels.get(key)
        if hit is None or hit[0] is not local_map.points_node:
            if len(self._levels) >= self.levels_size:
                self._levels.pop(next(iter(self._levels)))
            hit = self._levels[key] = (
                local_map.points_node,
                pooled_levels(self.field(local_map), top),
            )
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
        hit = memo.get(key)
        if hit is None or hit[0] is not local_map.points_node:
            if len(memo) >= self.size:
                memo.pop(next(iter(memo)))
            hit = memo[key] = (local_map.points_node, make(local_map.points_node))
        return hit[1]


def matching_points(points_query: np.ndarray, config: MatcherSettings) -> np.ndarray:
    """At most max_query_points query points: voxel-downsample with growing voxels
    (an adaptive voxel filter, as Hess et al. use), so far walls are not favoured."""
    points, voxel_m = points_query, config.resolution_m
    while config.max_query_points is not None and len(points) > config.max_query_points:
        points = voxel_downsample(points_query, voxel_m)
        voxel_m *= 1.25
    return points

"""Does one local map walk through space another one saw empty?

A scan-match score rewards points that land on the reference's walls, so repeated
structure (parallel corridors, rows of lecture halls) can score well at a wrong pose. A
wrong alignment also puts walls where the reference saw free space; this module counts
those: the share of the query's points inside the reference's *seen* area (the star-shaped
polygon of its points around the node) farther than ``clearance_m`` from any of its points.
Points outside the seen area (occluded or beyond range there) are neither for nor against.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from core.mapping.local_maps import LocalMap
from core.se2 import PoseLike, inverse, transform_points

RESOLUTION_M = 0.1


@dataclass(frozen=True)
class SeenSpace:
    """A node's seen-free mask and distance to its nearest point, on one grid (rows = y)."""

    free: np.ndarray
    distance_m: np.ndarray
    origin_xy: np.ndarray
    resolution_m: float

    def violations(self, points: np.ndarray, clearance_m: float) -> tuple[int, int]:
        """(points in the seen area far from every wall, points in the seen area)."""
        cells = np.floor((points - self.origin_xy) / self.resolution_m).astype(np.int64)
        rows, cols = self.free.shape
        inside = (
            (cells[:, 0] >= 0) & (cells[:, 0] < cols) & (cells[:, 1] >= 0) & (cells[:, 1] < rows)
        )
        cells = cells[inside]
        seen = self.free[cells[:, 1], cells[:, 0]] > 0
        far = self.distance_m[cells[:, 1], cells[:, 0]] > clearance_m
        return int(np.count_nonzero(seen & far)), int(np.count_nonzero(seen))


def seen_space(local_map: LocalMap, resolution_m: float = RESOLUTION_M) -> SeenSpace:
    """The area a node saw, from its points sorted by bearing around the node's origin."""
    points = local_map.points_node
    origin = np.minimum(points.min(axis=0), 0.0) - 1.0
    size = np.ceil((np.maximum(points.max(axis=0), 0.0) + 1.0 - origin) / resolution_m)
    cols, rows = size.astype(int) + 1
    polygon = np.vstack([[0.0, 0.0], points[np.argsort(np.arctan2(points[:, 1], points[:, 0]))]])
    free = np.zeros((rows, cols), dtype=np.uint8)
    cv2.fillPoly(free, [np.floor((polygon - origin) / resolution_m).astype(np.int32)], 1)
    walls = np.full((rows, cols), 255, dtype=np.uint8)
    cells = np.floor((points - origin) / resolution_m).astype(np.int64)
    walls[cells[:, 1], cells[:, 0]] = 0
    distance = cv2.distanceTransform(walls, cv2.DIST_L2, 3) * resolution_m
    return SeenSpace(free, distance, origin, resolution_m)


def violation_share(
    reference: SeenSpace,
    query: SeenSpace,
    reference_map: LocalMap,
    query_map: LocalMap,
    T_ref_query: PoseLike,
    clearance_m: float,
) -> float:
    """The larger of the two directions' shares of points in the other's seen free space."""
    shares = []
    for space, points in (
        (reference, transform_points(query_map.points_node, T_ref_query)),
        (query, transform_points(reference_map.points_node, inverse(T_ref_query))),
    ):
        bad, seen = space.violations(points, clearance_m)
        shares.append(bad / seen if seen else 0.0)
    return max(shares)

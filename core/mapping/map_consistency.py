"""Does one local map walk through space another one saw empty?

A scan-match score rewards points that land on the reference's walls, so repeated
structure (parallel corridors, rows of lecture halls) can score well at a wrong pose. A
wrong alignment also puts walls where the reference saw free space; this module counts
those: the share of the query's points inside the reference's *seen* area (the star-shaped
polygon of its points around the node) farther than ``clearance_m`` from any of its points.
Points outside the seen area (occluded or beyond range there) are neither for nor against.

The count runs compiled (``_counts``), the numpy expressions of ``transform_points`` and of
the cell lookup in one pass, the same floats: about 10 numpy calls per direction (each a few
microseconds over a few hundred points) for every match a loop closure may keep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numba
import numpy as np
from numba import types

from core.mapping.local_maps import LocalMap
from core.se2 import PoseLike, as_pose, inverse
from core.se2_kernels import fma

RESOLUTION_M = 0.1
_COUNTS = types.UniTuple(types.int64, 2)(
    types.Array(types.float64, 2, "C", readonly=True),
    types.float64,
    types.float64,
    types.float64,
    types.float64,
    types.float64,
    types.float64,
    types.float64,
    types.Array(types.uint8, 2, "C", readonly=True),
    types.Array(types.float32, 2, "C", readonly=True),
    types.float32,
)


@dataclass(frozen=True)
class SeenSpace:
    """A node's seen-free mask and distance to its nearest point, on one grid (rows = y)."""

    free: np.ndarray
    distance_m: np.ndarray
    origin_xy: np.ndarray
    resolution_m: float

    def violations(self, points: np.ndarray, clearance_m: float) -> tuple[int, int]:
        """(points in the seen area far from every wall, points in the seen area)."""
        return self.placed_violations(points, np.zeros(3), clearance_m)

    def placed_violations(
        self, points: np.ndarray, T_self_points: PoseLike, clearance_m: float
    ) -> tuple[int, int]:
        """``violations`` of ``points`` (n, 2) placed by ``T_self_points`` into this space's
        frame (``transform_points``)."""
        x, y, theta = as_pose(T_self_points).tolist()
        c, s = np.cos(theta), np.sin(theta)  # se2.rotation's
        origin_x, origin_y = np.asarray(self.origin_xy, dtype=np.float64).tolist()
        # numpy compares float32 distances with a Python float in float32 (NEP 50)
        return _counts(
            _read_only(np.asarray(points, dtype=np.float64).reshape(-1, 2)),
            x,
            y,
            float(c),
            float(s),
            origin_x,
            origin_y,
            float(self.resolution_m),
            _read_only(self.free),
            _read_only(self.distance_m),
            float(np.float32(clearance_m)),  # the kernel's float32: the same value
        )


def _read_only(array: np.ndarray) -> np.ndarray:
    """A C-contiguous read-only view (the kernel's one signature), copying only if needed."""
    view = np.ascontiguousarray(array).view()
    view.flags.writeable = False
    return view


@numba.njit(_COUNTS, cache=True, nogil=True)
def _counts(
    points: np.ndarray,
    x: float,
    y: float,
    c: float,
    s: float,
    origin_x: float,
    origin_y: float,
    resolution: float,
    free: np.ndarray,
    distance: np.ndarray,
    clearance: float,
) -> tuple[int, int]:
    """(far, seen) of ``points @ R.T + (x, y)``, R = [[c, -s], [s, c]], looked up as
    ``floor((p - origin) / resolution)``. numpy's matmul (OpenBLAS gemm) rounds each entry
    as fma(p1, R.T[1, j], p0 * R.T[0, j]) from 0.0, a single row (gemv) as
    fma(p0, R.T[0, j], p1 * R.T[1, j]) (``core.se2_kernels`` on the BLAS kernels)."""
    rows, cols = free.shape
    far = seen = 0
    one = points.shape[0] == 1
    for i in range(points.shape[0]):
        p0, p1 = points[i, 0], points[i, 1]
        if one:
            px, py = fma(p0, c, p1 * -s + 0.0), fma(p0, s, p1 * c + 0.0)
        else:
            px, py = fma(p1, -s, p0 * c + 0.0), fma(p1, c, p0 * s + 0.0)
        col = math.floor(((px + x) - origin_x) / resolution)
        row = math.floor(((py + y) - origin_y) / resolution)
        if 0 <= col < cols and 0 <= row < rows and free[row, col] > 0:
            seen += 1
            if distance[row, col] > clearance:
                far += 1
    return far, seen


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
    for space, points, placement in (
        (reference, query_map.points_node, T_ref_query),
        (query, reference_map.points_node, inverse(T_ref_query)),
    ):
        bad, seen = space.placed_violations(points, placement, clearance_m)
        shares.append(bad / seen if seen else 0.0)
    return max(shares)

"""Local maps: the laser points seen while a node was current, in that node's frame.

A node's local map is what the scan matcher aligns when it validates an edge (paper 4.1):
every scan taken while the node was current is projected into the node's frame with the
robot's pose relative to the node (from odometry), then voxel-downsampled so a map built
from many scans stays a few thousand points. The map is a value: read-only arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from core.errors import SemanticMapsError
from core.mapping.beam_kernels import beam_points
from core.mapping.match_kernels import frozen_view
from core.mapping.voxel_kernels import (
    cell_centroids,
    largest_squared_norm,
    voxel_cells,
    voxel_centroids,
    voxel_count,
)
from core.se2 import PoseLike, transform_points

DEFAULT_VOXEL_M = 0.05


class LocalMapError(SemanticMapsError):
    """A local map cannot be built from the scans given (shapes, values, parameters)."""


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=np.float64)
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class LocalMap:
    """Points (n, 2) in metres in the node's own frame; n may be 0 (nothing in range)."""

    points_node: np.ndarray
    _max_range_m: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        points = np.asarray(self.points_node, dtype=np.float64)
        if points.size == 0:
            points = points.reshape(0, 2)
        if points.ndim != 2 or points.shape[1] != 2:
            raise LocalMapError(f"local map points must have shape (n, 2), got {points.shape}")
        points = _frozen(points)
        # asked at every match of the map (its angular step, ``can_match``): kept once; the
        # floats of max(norm(points, axis=1)) (sqrt is monotonic), one compiled pass that
        # also checks the points are finite (a map is made at every front-end scan)
        squared = largest_squared_norm(points) if len(points) else 0.0
        if squared < 0.0:
            raise LocalMapError("local map points must be finite")
        object.__setattr__(self, "points_node", points)
        object.__setattr__(self, "_max_range_m", math.sqrt(squared))

    def __reduce__(self) -> tuple:
        """Unpickled through the constructor, so the copy's points are read-only too."""
        return (type(self), (self.points_node,))

    def __len__(self) -> int:
        return int(self.points_node.shape[0])

    @property
    def max_range_m(self) -> float:
        """Distance from the node's origin to its farthest point (0 when empty)."""
        return float(self._max_range_m)

    def transformed(self, T_other_node: PoseLike) -> np.ndarray:
        """The points in another frame, shape (n, 2), given the node's pose in it."""
        return transform_points(self.points_node, T_other_node)

    def occupied_grid(
        self, resolution_m: float, margin_m: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rasterize: (grid uint8 (rows=y, cols=x), 1 = a point fell in the cell; origin_xy).

        ``origin_xy`` (2,) is the node-frame position of the corner of cell [0, 0].
        """
        return rasterize_points(self.points_node, resolution_m, margin_m)


def rasterize_points(
    points_xy: np.ndarray, resolution_m: float, margin_m: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Grid uint8 (rows=y, cols=x) marking the cells hit by points (n, 2), plus origin_xy.

    The grid spans the points' bounding box grown by ``margin_m`` on every side; an empty
    point set gives a single empty cell at the origin.
    """
    if resolution_m <= 0.0:
        raise LocalMapError(f"grid resolution must be positive, got {resolution_m}")
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    if len(points) == 0:
        return np.zeros((1, 1), dtype=np.uint8), np.zeros(2)
    origin_xy = points.min(axis=0) - margin_m
    cells = np.floor((points - origin_xy) / resolution_m).astype(np.int64)
    extent = np.floor((points.max(axis=0) + margin_m - origin_xy) / resolution_m)
    cols, rows = extent.astype(np.int64) + 1
    grid = np.zeros((rows, cols), dtype=np.uint8)
    grid[cells[:, 1], cells[:, 0]] = 1
    return grid, origin_xy


def voxel_downsample(points_xy: np.ndarray, voxel_m: float) -> np.ndarray:
    """One point per occupied voxel (the centroid of its points), sorted by voxel, (m, 2):
    ``voxel_kernels.voxel_centroids``, the same floats as ``reference_voxel_downsample``."""
    if voxel_m <= 0.0:
        raise LocalMapError(f"voxel size must be positive, got {voxel_m}")
    points = np.ascontiguousarray(points_xy, dtype=np.float64).reshape(-1, 2)
    if len(points) == 0:
        return points
    return voxel_centroids(frozen_view(points), float(voxel_m))


def occupied_voxels(points_xy: np.ndarray, voxel_m: float) -> int:
    """``len(voxel_downsample(points_xy, voxel_m))`` without the centroids: a caller that
    searches for a voxel size (``match_memo.matching_points``) downsamples only once."""
    if voxel_m <= 0.0:
        raise LocalMapError(f"voxel size must be positive, got {voxel_m}")
    points = np.ascontiguousarray(points_xy, dtype=np.float64).reshape(-1, 2)
    return voxel_count(frozen_view(points), float(voxel_m)) if len(points) else 0


def voxel_keys(points_xy: np.ndarray, voxel_m: float) -> np.ndarray:
    """Each point's voxel (floor(x / voxel), floor(y / voxel)), (n, 2) int64: what
    ``voxel_union`` needs of a point set that is downsampled in many unions."""
    points = np.ascontiguousarray(points_xy, dtype=np.float64).reshape(-1, 2)
    return voxel_cells(frozen_view(points), float(voxel_m))


def voxel_union(parts: Sequence[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """``voxel_downsample`` of the union of point sets (k, 2) given with their
    ``voxel_keys`` (the same voxel size): the same floats, without dividing again."""
    if not parts:
        return np.zeros((0, 2))
    points = np.concatenate([p for p, _ in parts], dtype=np.float64)
    if len(points) == 0:
        return points
    cells = np.concatenate([k for _, k in parts], dtype=np.int64)
    return cell_centroids(frozen_view(points), frozen_view(cells))


def reference_voxel_downsample(points_xy: np.ndarray, voxel_m: float) -> np.ndarray:
    """``voxel_downsample`` by ``np.unique`` and ``np.bincount`` (the reference)."""
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    if len(points) == 0:
        return points
    cells = np.floor(points / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    keys = cells[:, 0] * (int(cells[:, 1].max()) + 1) + cells[:, 1]  # x-major, like axis=0
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.stack([np.bincount(inverse, weights=points[:, k]) for k in range(2)], axis=1)
    return sums / counts[:, None]


def scan_points_base(
    ranges_m: np.ndarray, beam_angles_rad: np.ndarray, T_base_laser: PoseLike, max_range_m: float
) -> np.ndarray:
    """The returns of one scan in the robot base frame, shape (k, 2).

    Beams with no return (NaN), non-positive ranges and ranges beyond ``max_range_m``
    are dropped: a reading at the sensor's maximum usually means "nothing there".
    """
    return beam_returns_base(ranges_m, beam_directions(beam_angles_rad), T_base_laser, max_range_m)


def beam_directions(beam_angles_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The beams' unit directions in the laser frame: (cos, sin), each (beams,), read-only."""
    angles = np.asarray(beam_angles_rad, dtype=np.float64).reshape(-1)
    return frozen_view(np.cos(angles)), frozen_view(np.sin(angles))


def beam_returns_base(
    ranges_m: np.ndarray,
    directions: tuple[np.ndarray, np.ndarray],
    T_base_laser: PoseLike,
    max_range_m: float,
) -> np.ndarray:
    """``scan_points_base`` with the beams' ``beam_directions``, which a node builder keeps
    per laser: the same floats (``beam_kernels``)."""
    ranges = np.ascontiguousarray(ranges_m, dtype=np.float64).reshape(-1)
    if ranges.shape != directions[0].shape:
        raise LocalMapError(f"scan has {ranges.size} ranges but {directions[0].size} beam angles")
    points_laser = beam_points(frozen_view(ranges), *directions, float(max_range_m))
    return transform_points(points_laser, T_base_laser)


def build_local_map(
    scans: Sequence[tuple[np.ndarray, PoseLike]],
    beam_angles_rad: np.ndarray,
    T_base_laser: PoseLike,
    max_range_m: float,
    voxel_m: float = DEFAULT_VOXEL_M,
) -> LocalMap:
    """A node's local map from (ranges_m (beams,), T_node_base (x, y, theta)) pairs.

    Every return is mapped into the node frame through T_node_base * T_base_laser and the
    union is voxel-downsampled at ``voxel_m`` (5 cm by default) to bound its size.
    """
    if max_range_m <= 0.0:
        raise LocalMapError(f"max_range_m must be positive, got {max_range_m}")
    return local_map_from_points(
        [
            (scan_points_base(ranges_m, beam_angles_rad, T_base_laser, max_range_m), T_node_base)
            for ranges_m, T_node_base in scans
        ],
        voxel_m,
    )


def local_map_from_points(
    scans: Sequence[tuple[np.ndarray, PoseLike]], voxel_m: float = DEFAULT_VOXEL_M
) -> LocalMap:
    """A node's local map from (points_base (k, 2), T_node_base (x, y, theta)) pairs:
    each scan's returns, already in the base frame, mapped into the node frame, the union
    voxel-downsampled at ``voxel_m``."""
    chunks = [np.zeros((0, 2))]
    for points_base, T_node_base in scans:
        chunks.append(transform_points(points_base, T_node_base))
    return LocalMap(voxel_downsample(np.concatenate(chunks), voxel_m))


def merged_map(
    maps: Sequence[LocalMap], T_centre_maps: Sequence[PoseLike], voxel_m: float = DEFAULT_VOXEL_M
) -> LocalMap:
    """Several local maps joined in one frame: each map's points through its pose in that
    frame (the centre node's), the union voxel-downsampled at ``voxel_m``."""
    return local_map_from_points(
        [(m.points_node, T) for m, T in zip(maps, T_centre_maps, strict=True)], voxel_m
    )

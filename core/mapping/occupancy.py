"""The occupancy grid of one particle, on demand: its node poses applied to the local maps.

Each node's points are placed in the world with the particle's mean pose; the area a node
saw is filled free (the star-shaped polygon of its points around the node, sorted by
bearing), then every cell a point fell in is occupied. Values follow ROS map_server:
-1 unknown, 0 free, 100 occupied; rows are y, columns x, cell [0, 0] at ``origin_xy``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from core.mapping.local_maps import LocalMap
from core.se2 import transform_points

UNKNOWN, FREE, OCCUPIED = -1, 0, 100


@dataclass(frozen=True)
class OccupancyGrid:
    cells: np.ndarray
    resolution_m: float
    origin_xy: tuple[float, float]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) in world metres, for plotting."""
        rows, cols = self.cells.shape
        x0, y0 = self.origin_xy
        return x0, x0 + cols * self.resolution_m, y0, y0 + rows * self.resolution_m


def _free_polygon(points_node: np.ndarray) -> np.ndarray:
    """Points sorted by bearing around the node origin, with the origin first, (m, 2)."""
    bearings = np.arctan2(points_node[:, 1], points_node[:, 0])
    return np.vstack([[0.0, 0.0], points_node[np.argsort(bearings)]])


def occupancy_grid(
    T_world_nodes: np.ndarray,
    local_maps: Sequence[LocalMap],
    resolution_m: float = 0.1,
    margin_m: float = 1.0,
) -> OccupancyGrid:
    """Grid of a whole map from node poses (n, 3) and the nodes' local maps."""
    world_points = [transform_points(m.points_node, T) for T, m in zip(T_world_nodes, local_maps)]
    everything = np.vstack([T_world_nodes[:, :2], *world_points])
    origin = everything.min(axis=0) - margin_m
    cols, rows = (
        np.ceil((everything.max(axis=0) + margin_m - origin) / resolution_m).astype(int) + 1
    )
    seen = np.zeros((rows, cols), dtype=np.uint8)
    hits = np.zeros((rows, cols), dtype=np.uint8)
    for T, local_map, points in zip(T_world_nodes, local_maps, world_points):
        if len(points) < 3:
            continue
        polygon = transform_points(_free_polygon(local_map.points_node), T)
        cv2.fillPoly(seen, [_cells(polygon, origin, resolution_m)], 1)
        cells = _cells(points, origin, resolution_m)
        hits[cells[:, 1], cells[:, 0]] = 1
    grid = np.full((rows, cols), UNKNOWN, dtype=np.int8)
    grid[seen > 0] = FREE
    grid[hits > 0] = OCCUPIED
    return OccupancyGrid(grid, resolution_m, (float(origin[0]), float(origin[1])))


def _cells(points: np.ndarray, origin: np.ndarray, resolution_m: float) -> np.ndarray:
    return np.floor((points - origin) / resolution_m).astype(np.int32)

"""The simulated world: a boolean wall grid plus the ground-truth region map.

Grid cell ``[ix, iy]`` covers world ``[origin_x + ix*res, origin_x + (ix+1)*res)`` in x and
likewise in y. For CARMEN maps the world frame has its origin at the corner of the map's
cell (0, 0) (see ``core.tours.recipes``), so padding shifts ``origin_m`` to negative values.
Walls drawn from segments use OpenCV, whose pixel centres sit at integer coordinates:
a world point maps to OpenCV ``(col, row) = (v - 0.5, u - 0.5)`` with ``u, v`` in cells.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from core.errors import ConfigError
from core.tours.format import Region
from core.tours.recipes import GridWorldSpec, RegionSpec, VectorWorldSpec
from core.tours.simulation.carmen_map import read_carmen_map, read_carmen_tags

Point = tuple[float, float]
_SHIFT = 4  # OpenCV sub-pixel bits: world points are drawn with 1/16-cell precision


@dataclass(frozen=True)
class World:
    """Walls ``occupied[ix, iy]`` (bool) at ``resolution_m``; ``origin_m`` = corner of cell 0."""

    name: str
    occupied: np.ndarray
    resolution_m: float
    origin_m: Point
    regions: tuple[Region, ...] = ()
    outdoor_polygons: tuple[tuple[Point, ...], ...] = ()

    def cells_of(self, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integer cell indices (ix, iy) of world points (may fall outside the grid)."""
        ix = np.floor((np.asarray(x_m) - self.origin_m[0]) / self.resolution_m).astype(int)
        iy = np.floor((np.asarray(y_m) - self.origin_m[1]) / self.resolution_m).astype(int)
        return ix, iy

    def free_mask(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """True where a point is inside the grid and not a wall (points outside are not free)."""
        ix, iy = self.cells_of(x_m, y_m)
        inside = (
            (ix >= 0) & (iy >= 0) & (ix < self.occupied.shape[0]) & (iy < self.occupied.shape[1])
        )
        free = np.zeros(ix.shape, dtype=bool)
        free[inside] = ~self.occupied[ix[inside], iy[inside]]
        return free

    def is_free(self, x_m: float, y_m: float) -> bool:
        """Whether the robot may stand at world point (x_m, y_m)."""
        return bool(self.free_mask(np.array([x_m]), np.array([y_m]))[0])

    def region_at(self, x_m: float, y_m: float) -> Region | None:
        """The first region whose polygon contains the point, or None."""
        for region in self.regions:
            if point_in_polygon((x_m, y_m), region.polygon):
                return region
        return None


def point_in_polygon(point: Point, polygon: list[Point] | tuple[Point, ...]) -> bool:
    """Even-odd rule test of a point against a polygon (world metres)."""
    x, y = point
    vertices = np.asarray(polygon, dtype=float)
    x1, y1 = vertices[:, 0], vertices[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    crosses = (y1 > y) != (y2 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    return bool(np.count_nonzero(crosses & (x < x_cross)) % 2)


def _cv_points(points_m: np.ndarray, origin_m: Point, resolution_m: float) -> np.ndarray:
    """World points (N, 2) -> OpenCV fixed-point (col, row) = (iy, ix) coordinates."""
    u = (points_m[:, 0] - origin_m[0]) / resolution_m - 0.5
    v = (points_m[:, 1] - origin_m[1]) / resolution_m - 0.5
    return np.round(np.stack([v, u], axis=1) * (1 << _SHIFT)).astype(np.int32)


def _wall_outline(wall: tuple[float, float, float, float], half_m: float) -> np.ndarray:
    """Corners (4, 2) of a wall segment buffered by ``half_m``, square caps (world metres)."""
    p1, p2 = np.array(wall[:2], dtype=float), np.array(wall[2:], dtype=float)
    along = p2 - p1
    length = float(np.hypot(*along))
    along = along / length if length > 0.0 else np.array([1.0, 0.0])
    across = np.array([-along[1], along[0]])
    a, n = along * half_m, across * half_m
    return np.array([p1 - a - n, p2 + a - n, p2 + a + n, p1 - a + n])


def draw_walls(
    grid: np.ndarray,
    walls: list[tuple[float, float, float, float]],
    origin_m: Point,
    resolution_m: float,
    thickness_m: float,
) -> None:
    """Rasterize wall segments (x1, y1, x2, y2 in metres) into ``grid`` (uint8, in place).

    Walls up to one cell thick are 4-connected lines, so no ray slips diagonally through;
    thicker walls are filled rectangles (OpenCV's thick lines drift under sub-pixel shift).
    """
    for wall in walls:
        if thickness_m <= 1.5 * resolution_m:
            ends = _cv_points(np.array(wall, dtype=float).reshape(2, 2), origin_m, resolution_m)
            cv2.line(
                grid,
                tuple(int(c) for c in ends[0]),
                tuple(int(c) for c in ends[1]),
                1,
                thickness=1,
                lineType=cv2.LINE_4,
                shift=_SHIFT,
            )
        else:
            # OpenCV fills pixels whose centres touch the outline: shrink by a quarter cell
            half_m = thickness_m / 2 - resolution_m / 4
            outline = _cv_points(_wall_outline(wall, half_m), origin_m, resolution_m)
            cv2.fillConvexPoly(
                grid, outline.reshape(-1, 1, 2), 1, lineType=cv2.LINE_8, shift=_SHIFT
            )


def clear_polygons(
    grid: np.ndarray, polygons: list[list[Point]], origin_m: Point, resolution_m: float
) -> None:
    """Set every cell inside the polygons (world metres) to free (0), in place."""
    for polygon in polygons:
        points = _cv_points(np.asarray(polygon, dtype=float), origin_m, resolution_m)
        cv2.fillPoly(grid, [points.reshape(-1, 1, 2)], 0, lineType=cv2.LINE_8, shift=_SHIFT)


def _region(spec: RegionSpec) -> Region:
    return Region(
        id=spec.id,
        label=spec.label,
        type=spec.type,
        polygon=[(x, y) for x, y in spec.polygon],
        outdoor=spec.outdoor,
    )


def _tagged_regions(spec: GridWorldSpec, spec_dir: Path, resolution_m: float) -> list[Region]:
    """Regions from the tag file's polygons named in ``spec.tagged_regions``."""
    if not spec.tagged_regions:
        return []
    if spec.tag_file is None:
        raise ConfigError(f"world {spec.name!r}: tagged_regions given but no tag_file")
    tag_path = spec_dir / spec.tag_file
    tags = {tag.name: tag for tag in read_carmen_tags(tag_path, resolution_m)}
    regions = []
    for name, label in spec.tagged_regions.items():
        tag = tags.get(name)
        if tag is None or tag.kind != "polygon" or len(tag.points_m) < 3:
            raise ConfigError(
                f"{tag_path}: tagged_regions names {name!r}, which is not a "
                "polygon of 3 or more points in the tag file"
            )
        regions.append(
            Region(
                id=label.id or name,
                label=label.label,
                type=label.type,
                polygon=list(tag.points_m),
                outdoor=label.outdoor,
            )
        )
    return regions


def grid_world(spec: GridWorldSpec, spec_dir: Path) -> World:
    """A World from a CARMEN map: threshold, unknown cells, padding, outdoor, extra walls."""
    gridmap = read_carmen_map(spec_dir / spec.map_file)
    res = gridmap.resolution_m
    known = gridmap.occupancy >= 0.0
    walls = np.where(known, gridmap.occupancy > spec.occupied_threshold, spec.unknown_is_occupied)
    pad = int(np.ceil(spec.padding_m / res))
    grid = np.pad(walls.astype(np.uint8), pad, constant_values=0)
    origin = (-pad * res, -pad * res)
    clear_polygons(grid, spec.outdoor, origin, res)
    draw_walls(grid, list(spec.walls), origin, res, thickness_m=res)
    regions = _tagged_regions(spec, spec_dir, res) + [_region(r) for r in spec.regions]
    return _frozen_world(spec.name, grid, res, origin, regions, spec.outdoor)


def vector_world(spec: VectorWorldSpec) -> World:
    """A World from wall segments, rasterized at ``resolution_m`` with a free 1 m margin."""
    points = np.array(spec.walls, dtype=float).reshape(-1, 2)
    for polygon in spec.outdoor:
        points = np.vstack([points, np.asarray(polygon, dtype=float)])
    for region in spec.regions:
        points = np.vstack([points, np.asarray(region.polygon, dtype=float)])
    margin = 1.0 + spec.wall_thickness_m
    res = spec.resolution_m
    low = np.floor((points.min(axis=0) - margin) / res) * res
    shape = np.ceil((points.max(axis=0) + margin - low) / res).astype(int)
    grid = np.zeros((int(shape[0]), int(shape[1])), dtype=np.uint8)
    origin = (float(low[0]), float(low[1]))
    draw_walls(grid, list(spec.walls), origin, res, spec.wall_thickness_m)
    clear_polygons(grid, spec.outdoor, origin, res)
    regions = [_region(r) for r in spec.regions]
    return _frozen_world(spec.name, grid, res, origin, regions, spec.outdoor)


def _frozen_world(
    name: str,
    grid: np.ndarray,
    res: float,
    origin: Point,
    regions: list[Region],
    outdoor: list[list[Point]],
) -> World:
    occupied = grid.astype(bool)
    occupied.setflags(write=False)
    return World(
        name=name,
        occupied=occupied,
        resolution_m=res,
        origin_m=origin,
        regions=tuple(regions),
        outdoor_polygons=tuple(tuple((x, y) for x, y in poly) for poly in outdoor),
    )


def world_from_spec(spec: GridWorldSpec | VectorWorldSpec, spec_dir: Path) -> World:
    """Build the World a spec describes; relative paths resolve against ``spec_dir``."""
    if isinstance(spec, GridWorldSpec):
        return grid_world(spec, spec_dir)
    return vector_world(spec)

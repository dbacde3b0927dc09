"""A Stata floor as a map the grounding model can walk: free-space nodes, regions, objects.

The route-direction corpus (``core.language.stata_corpus``) was written about real floors
whose maps ship with the sample tours' sources (``sample_tours/sources/stata``): a CARMEN
occupancy grid, hand-drawn region polygons ``R1..Rn`` (the corpus's routes run "R17 to R5"
between them) and, for floor 1, 512 object tags ("elevator", "cafe", "stair", "123", ...).
``floor_map`` turns them into what a robot's map would be after a tour of the whole floor:
nodes on a lattice of free space (``SPACING_M`` apart, ``CLEARANCE_M`` from any wall), edges
between lattice neighbours whose straight segment is free, each node's region, and where
each object is (its nearest node). Only the largest connected part of the lattice is kept.

Positions are world metres (map cell × resolution, as in the tours).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.language.grounding_graph import GroundingGraph
from core.tours.samples import sample_tours_dir
from core.tours.simulation.carmen_map import CarmenGridMap, read_carmen_map, read_carmen_tags
from core.tours.simulation.world import point_in_polygon

SPACING_M = 2.0  # lattice step: about a node every 2 m, as the sample tours space theirs
CLEARANCE_M = 0.3  # a node is this far from any occupied or unknown cell (one cell)
FREE_BELOW = 0.25  # P(occupied) below this is free space
OBJECT_REACH_M = 4.0  # an object is at its nearest node only if that is this close

# floor 8's sources hold regions but no object tags, so its landmarks cannot be placed
FLOORS = {
    1: ("direction_floor_1_small.cmf", "df1_small_groundtruth.tag", "df1_small_tags.tag"),
}


@dataclass(frozen=True)
class FloorMap:
    """Nodes ``graph.xy_m (n, 2)`` with edges, region polygons by name, each node's region
    (``node_region[i]``, None outside every polygon) and the nodes at each object name."""

    floor: int
    graph: GroundingGraph
    regions: dict[str, tuple[tuple[float, float], ...]]
    node_region: tuple[str | None, ...]
    objects: dict[str, tuple[int, ...]]

    def region_distance_m(self, node: int, region: str) -> float:
        """Straight-line distance (m) from a node to a region's polygon (0 inside it)."""
        point = (float(self.graph.xy_m[node, 0]), float(self.graph.xy_m[node, 1]))
        polygon = self.regions[region]
        if point_in_polygon(point, polygon):
            return 0.0
        return min(
            _segment_distance(point, a, b) for a, b in zip(polygon, polygon[1:] + polygon[:1])
        )

    def region_node(self, region: str) -> int:
        """The node nearest the region polygon's vertex mean, preferring nodes inside it."""
        polygon = np.array(self.regions[region])
        inside = [i for i, r in enumerate(self.node_region) if r == region]
        pool = np.array(inside) if inside else np.arange(self.graph.n_nodes)
        gaps = np.linalg.norm(self.graph.xy_m[pool] - polygon.mean(axis=0), axis=1)
        return int(pool[np.argmin(gaps)])


def stata_dir() -> Path:
    return sample_tours_dir() / "sources" / "stata"


def floor_map(floor: int, folder: Path | None = None) -> FloorMap:
    """The floor's lattice map (``FLOORS``: floor 1) from ``folder`` (default: the shipped
    sources)."""
    folder = stata_dir() if folder is None else Path(folder)
    map_name, regions_name, objects_name = FLOORS[floor]
    grid = read_carmen_map(folder / map_name)
    xy, edges = _lattice(grid)
    graph = GroundingGraph(xy, tuple(edges))
    regions = {
        t.name: t.points_m
        for t in read_carmen_tags(folder / regions_name, grid.resolution_m)
        if t.kind == "polygon" and len(t.points_m) >= 3
    }
    node_region = tuple(
        next((name for name, poly in regions.items() if point_in_polygon((x, y), poly)), None)
        for x, y in xy
    )
    objects: dict[str, list[int]] = {}
    for tag in read_carmen_tags(folder / objects_name, grid.resolution_m):
        at = np.array(tag.points_m).mean(axis=0)
        gaps = np.linalg.norm(xy - at, axis=1)
        if gaps.min() <= OBJECT_REACH_M:
            objects.setdefault(tag.name.lower(), []).append(int(np.argmin(gaps)))
    return FloorMap(
        floor, graph, regions, node_region, {k: tuple(sorted(set(v))) for k, v in objects.items()}
    )


def _lattice(grid: CarmenGridMap) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Lattice nodes (n, 2) in free space with clearance, and the edges between 8-neighbours
    whose segment crosses only free cells, restricted to the largest connected part."""
    free = (grid.occupancy >= 0.0) & (grid.occupancy < FREE_BELOW)
    clear = _eroded(free, max(1, round(CLEARANCE_M / grid.resolution_m)))
    step = max(1, round(SPACING_M / grid.resolution_m))
    index: dict[tuple[int, int], int] = {}
    cells: list[tuple[int, int]] = []
    for ix in range(0, grid.size_x, step):
        for iy in range(0, grid.size_y, step):
            if clear[ix, iy]:
                index[(ix // step, iy // step)] = len(cells)
                cells.append((ix, iy))
    edges = []
    for (gx, gy), i in index.items():
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            j = index.get((gx + dx, gy + dy))
            if j is not None and _segment_free(free, cells[i], cells[j]):
                edges.append((i, j))
    keep = _largest_component(len(cells), edges)
    renumber = {old: new for new, old in enumerate(keep)}
    xy = np.array([cells[i] for i in keep], dtype=float) * grid.resolution_m
    kept = [(renumber[i], renumber[j]) for i, j in edges if i in renumber and j in renumber]
    return xy, kept


def _eroded(free: np.ndarray, radius: int) -> np.ndarray:
    """Cells whose whole square neighbourhood of ``radius`` cells is free."""
    padded = np.pad(free, radius, constant_values=False)
    out = np.ones_like(free)
    nx, ny = free.shape
    for dx in range(2 * radius + 1):
        for dy in range(2 * radius + 1):
            out &= padded[dx : dx + nx, dy : dy + ny]
    return out


def _segment_free(free: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    samples = max(abs(b[0] - a[0]), abs(b[1] - a[1])) + 1
    xs = np.rint(np.linspace(a[0], b[0], samples)).astype(int)
    ys = np.rint(np.linspace(a[1], b[1], samples)).astype(int)
    return bool(free[xs, ys].all())


def _largest_component(n: int, edges: list[tuple[int, int]]) -> list[int]:
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in edges:
        parent[root(i)] = root(j)
    roots = [root(i) for i in range(n)]
    biggest = max(set(roots), key=roots.count) if n else 0
    return [i for i in range(n) if roots[i] == biggest]


def _segment_distance(
    p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]
) -> float:
    ax, ay = b[0] - a[0], b[1] - a[1]
    length2 = ax * ax + ay * ay
    t = 0.0 if length2 == 0 else ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / length2
    t = min(1.0, max(0.0, t))
    return math.hypot(p[0] - a[0] - t * ax, p[1] - a[1] - t * ay)

"""Whole-map layers: the occupancy grid image, the edges by kind, dashed truth, the route,
the robot, the selection ring and the names of labelled regions.

Each layer owns its handles and changes them in place (new points, image, position);
handles are made once and removed only when their content disappears.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from core.mapping.occupancy import OCCUPIED, UNKNOWN, OccupancyGrid
from core.mapping.snapshot import EdgeSnapshot, NodeSnapshot
from frontend import colours as palette
from frontend.geometry import (
    arrow_mesh,
    dashed_segments,
    ellipse_segments,
    polyline_segments,
    yaw_wxyz,
)

EDGE_Z_M, TRUTH_Z_M, ROUTE_Z_M = 0.08, 0.04, 0.12
EDGE_PIXELS = {"temporal": 2.0, "metric": 3.5, "semantic": 3.5}
REGION_GAP_M = 8.0  # nodes of one label closer than this form one region
REGION_LABEL_Y_M = 3.2  # region names sit above their pies


def grid_image(grid: OccupancyGrid) -> np.ndarray:
    """RGB image (rows, cols, 3) of the grid, row 0 = smallest y, as viser lays it on the plane."""
    image = np.empty((*grid.cells.shape, 3), dtype=np.uint8)
    image[:] = palette.GRID_FREE
    image[grid.cells == UNKNOWN] = palette.GRID_UNKNOWN
    image[grid.cells == OCCUPIED] = palette.GRID_OCCUPIED
    return image  # viser draws row 0 at the image's -y edge: no flip


class GridLayer:
    """The occupancy grid as one image lying on z = 0; clicks report the ground point."""

    def __init__(self, scene, on_click_xy: Callable[[float, float], None]) -> None:
        self.scene, self.on_click_xy = scene, on_click_xy
        self.handle = None
        self.extent: tuple[float, float, float, float] | None = None
        self.created = 0

    def update(self, grid: OccupancyGrid) -> None:
        x0, x1, y0, y1 = self.extent = grid.extent
        image = grid_image(grid)
        centre = ((x0 + x1) / 2, (y0 + y1) / 2, 0.0)
        if self.handle is None:
            self.handle = self.scene.add_image(
                "/map/grid",
                image,
                x1 - x0,
                y1 - y0,
                format="png",
                position=centre,
                cast_shadow=False,
                receive_shadow=False,
            )
            self.handle.on_click(self._clicked)
            self.created += 1
            return
        self.handle.image = image
        self.handle.render_width, self.handle.render_height = x1 - x0, y1 - y0
        self.handle.position = centre

    def _clicked(self, event) -> None:
        origin, direction = np.asarray(event.ray_origin), np.asarray(event.ray_direction)
        if abs(direction[2]) < 1e-9:
            return
        ground = origin - origin[2] / direction[2] * direction
        self.on_click_xy(float(ground[0]), float(ground[1]))


class EdgeLayer:
    """One line-segments handle per edge kind; ``keys`` holds the edges drawn."""

    def __init__(self, scene) -> None:
        self.scene = scene
        self.handles: dict[str, object] = {}
        self.keys: dict[str, set[tuple[int, int]]] = {}
        self.created = self.removed = 0
        self._drawn: dict[str, np.ndarray] = {}

    def update(self, positions_xy: np.ndarray, edges: tuple[EdgeSnapshot, ...]) -> None:
        by_kind: dict[str, list[tuple[int, int]]] = {}
        for edge in edges:
            by_kind.setdefault(edge.kind, []).append((edge.i, edge.j))
        for kind, pairs in by_kind.items():
            segments = np.zeros((len(pairs), 2, 3))
            segments[:, :, :2] = positions_xy[np.array(pairs)]
            segments[:, :, 2] = EDGE_Z_M + (0.01 if kind != "temporal" else 0.0)
            self._show(kind, segments)
            self.keys[kind] = set(pairs)
        for kind in set(self.handles) - set(by_kind):
            self.handles.pop(kind).remove()
            self.keys.pop(kind, None)
            self._drawn.pop(kind, None)
            self.removed += 1

    def _show(self, kind: str, segments: np.ndarray) -> None:
        drawn = self._drawn.get(kind)
        if (
            drawn is not None
            and drawn.shape == segments.shape
            and np.abs(drawn - segments).max(initial=0.0) < 0.01
        ):
            return
        self._drawn[kind] = segments
        if kind in self.handles:
            self.handles[kind].points = segments
            return
        self.handles[kind] = self.scene.add_line_segments(
            f"/map/edges/{kind}",
            segments,
            palette.edge_colour(kind),
            thickness=EDGE_PIXELS.get(kind, 2.0),
            thickness_units="screen",
        )
        self.created += 1


class LineLayer:
    """One optional line-segments handle (the dashed true path, the highlighted route)."""

    def __init__(self, scene, name: str, colour, pixels: float) -> None:
        self.scene, self.name, self.colour, self.pixels = scene, name, colour, pixels
        self.handle = None
        self._drawn: np.ndarray | None = None

    def show(self, segments: np.ndarray | None) -> None:
        if segments is None or not len(segments):
            if self.handle is not None:
                self.handle.remove()
            self.handle, self._drawn = None, None
            return
        if (
            self._drawn is not None
            and self._drawn.shape == segments.shape
            and np.allclose(self._drawn, segments, atol=0.01)
        ):
            return
        self._drawn = segments
        if self.handle is None:
            self.handle = self.scene.add_line_segments(
                self.name, segments, self.colour, thickness=self.pixels, thickness_units="screen"
            )
        else:
            self.handle.points = segments


def truth_segments(true_path_xy: np.ndarray | None) -> np.ndarray | None:
    return None if true_path_xy is None else dashed_segments(true_path_xy, z_m=TRUTH_Z_M)


def route_segments(positions_xy: np.ndarray, route_nodes: tuple[int, ...]) -> np.ndarray | None:
    if len(route_nodes) < 2:
        return None
    return polyline_segments(positions_xy[list(route_nodes)], z_m=ROUTE_Z_M)


def ring_segments(xy: tuple[float, float] | None, radius_m: float = 0.8) -> np.ndarray | None:
    if xy is None:
        return None
    segments = ellipse_segments(np.eye(2) * radius_m**2, z_m=0.2, segments=32)
    segments[:, :, :2] += np.asarray(xy)
    return segments


class RobotLayer:
    """The robot's pose as a red chevron (made at the first pose, removed without one)."""

    def __init__(self, scene, length_m: float = 2.4) -> None:
        self.scene, self.length_m = scene, length_m
        self.frame = None

    def update(self, pose: tuple[float, float, float] | None) -> None:
        if pose is None:
            if self.frame is not None:
                self.frame.remove()
            self.frame = None
            return
        if self.frame is None:
            self.frame = self.scene.add_frame("/map/robot", show_axes=False)
            self.scene.add_mesh_simple(
                "/map/robot/arrow",
                *arrow_mesh(self.length_m),
                color=palette.ROBOT,
                side="double",
                position=(0.0, 0.0, 1.2),
                cast_shadow=False,
            )
        self.frame.position = (pose[0], pose[1], 0.0)
        self.frame.wxyz = yaw_wxyz(pose[2])


def regions(
    nodes: tuple[NodeSnapshot, ...], labels: list[str | None]
) -> list[tuple[str, np.ndarray]]:
    """(label, centroid xy) per cluster of nodes sharing a likeliest label, by first node."""
    found = []
    for label in dict.fromkeys(label for label in labels if label is not None):
        xy = np.array([n.pose[:2] for n, own in zip(nodes, labels) if own == label])
        cluster = np.full(len(xy), -1)
        for seed in range(len(xy)):
            if cluster[seed] < 0:
                _grow(xy, cluster, seed, cluster.max() + 1)
        found += [(label, xy[cluster == c].mean(axis=0)) for c in range(cluster.max() + 1)]
    return found


def _grow(xy: np.ndarray, cluster: np.ndarray, seed: int, index: int) -> None:
    stack = [seed]
    cluster[seed] = index
    while stack:
        k = stack.pop()
        near = np.flatnonzero((np.linalg.norm(xy - xy[k], axis=1) < REGION_GAP_M) & (cluster < 0))
        cluster[near] = index
        stack.extend(near.tolist())


class RegionLabelLayer:
    """The name of every labelled region as screen-space text above its nodes."""

    def __init__(self, scene) -> None:
        self.scene = scene
        self.handles: dict[str, object] = {}
        self._placed: dict[str, tuple[str, tuple[float, float, float]]] = {}
        self._serial = 0

    def update(self, nodes: tuple[NodeSnapshot, ...], labels: list[str | None]) -> None:
        wanted = {}
        for label, xy in regions(nodes, labels):
            count = sum(1 for key in wanted if wanted[key][0] == label)
            wanted[f"{label}#{count}"] = (
                label,
                (float(xy[0]), float(xy[1]) + REGION_LABEL_Y_M, 1.0),
            )
        for key, (text, position) in wanted.items():
            if self._placed.get(key) == (text, position):
                continue
            if key in self.handles:
                self.handles[key].position = position
            else:
                self._serial += 1
                self.handles[key] = self.scene.add_label(
                    f"/map/regions/{self._serial}",
                    text,
                    position=position,
                    anchor="bottom-center",
                    font_screen_scale=1.2,
                )
            self._placed[key] = (text, position)
        for key in set(self.handles) - set(wanted):
            self.handles.pop(key).remove()
            self._placed.pop(key, None)

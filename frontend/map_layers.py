"""Whole-map layers: the occupancy grid image, the edges by kind, dashed truth, the route,
the robot and the selection ring (region names: ``frontend.region_labels``).

Each layer owns its handles and changes them in place (new points, image, position);
handles are made once and removed only when their content disappears.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np
import viser

from core.mapping.local_maps import LocalMap
from core.mapping.occupancy import OCCUPIED, UNKNOWN, OccupancyGrid, occupancy_grid
from core.mapping.snapshot import EdgeSnapshot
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


def grid_image(grid: OccupancyGrid) -> np.ndarray:
    """RGB image (rows, cols, 3) of the grid, row 0 = smallest y, as viser lays it on the plane."""
    image = np.empty((*grid.cells.shape, 3), dtype=np.uint8)
    image[:] = palette.GRID_FREE
    image[grid.cells == UNKNOWN] = palette.GRID_UNKNOWN
    image[grid.cells == OCCUPIED] = palette.GRID_OCCUPIED
    return image  # viser draws row 0 at the image's -y edge: no flip


class GridLayer:
    """The occupancy grid as one image lying on z = 0; clicks report the ground point."""

    def __init__(
        self,
        scene: viser.SceneApi,
        on_click_xy: Callable[[float, float], None],
        root: str = "/map",
    ) -> None:
        self.scene, self.on_click_xy, self.root = scene, on_click_xy, root
        self.handle: viser.ImageHandle | None = None
        self.extent: tuple[float, float, float, float] | None = None
        self.created = 0
        self.resolution_m, self.interval_s = 0.1, 1.0
        self.source: tuple[np.ndarray, Sequence[LocalMap]] | None = None  # node poses, maps
        self.gridded_poses: np.ndarray | None = None
        self._time = -np.inf

    def refresh(self, force: bool) -> None:
        """Rebuild the grid from ``source`` when the poses moved (at most every
        ``interval_s`` unless ``force``): the costliest layer."""
        if self.source is None:
            return
        poses, local_maps = self.source
        n = min(len(poses), len(local_maps))
        if n == 0 or not self._stale(poses[:n]):
            return
        if not force and time.monotonic() - self._time < self.interval_s:
            return
        self.update(occupancy_grid(poses[:n], local_maps[:n], self.resolution_m))
        self.gridded_poses, self._time = poses[:n].copy(), time.monotonic()

    def _stale(self, poses: np.ndarray) -> bool:
        drawn = self.gridded_poses
        return (
            drawn is None
            or drawn.shape != poses.shape
            or float(np.abs(drawn[:, :2] - poses[:, :2]).max(initial=0.0)) > 0.05
        )

    def update(self, grid: OccupancyGrid) -> None:
        """Lay the grid's image over its extent (one handle, changed in place)."""
        x0, x1, y0, y1 = self.extent = grid.extent
        image = grid_image(grid)
        centre = ((x0 + x1) / 2, (y0 + y1) / 2, 0.0)
        if self.handle is None:
            self.handle = self.scene.add_image(
                f"{self.root}/grid/image",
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
        self.handle.image, self.handle.visible = image, True
        self.handle.render_width, self.handle.render_height = x1 - x0, y1 - y0
        self.handle.position = centre

    def clear(self) -> None:
        """No grid (a map without nodes)."""
        if self.handle is not None:
            self.handle.visible = False

    def _clicked(self, event: viser.SceneNodePointerEvent) -> None:
        origin, direction = np.asarray(event.ray_origin), np.asarray(event.ray_direction)
        if abs(direction[2]) < 1e-9:
            return
        ground = origin - origin[2] / direction[2] * direction
        self.on_click_xy(float(ground[0]), float(ground[1]))


class EdgeLayer:
    """One line-segments handle per edge kind, each under its kind's frame
    (``{root}/edges/{kind}``, which the scene makes so a reviewer can hide one kind);
    ``keys`` holds the edges drawn."""

    def __init__(self, scene: viser.SceneApi, root: str = "/map") -> None:
        self.scene, self.root = scene, root
        self.handles: dict[str, viser.LineSegmentsHandle] = {}
        self.keys: dict[str, set[tuple[int, int]]] = {}
        self.created = self.removed = 0
        self._drawn: dict[str, np.ndarray] = {}

    def update(self, positions_xy: np.ndarray, edges: tuple[EdgeSnapshot, ...]) -> None:
        """Draw ``edges`` between nodes at ``positions_xy`` (n, 2) m; drop kinds now absent."""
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
            f"{self.root}/edges/{kind}/lines",
            segments,
            palette.edge_colour(kind),
            thickness=EDGE_PIXELS.get(kind, 2.0),
            thickness_units="screen",
        )
        self.created += 1


class LineLayer:
    """One optional line-segments handle (the dashed true path, the highlighted route)."""

    def __init__(
        self, scene: viser.SceneApi, name: str, colour: palette.RGB, pixels: float
    ) -> None:
        self.scene, self.name, self.colour, self.pixels = scene, name, colour, pixels
        self.handle: viser.LineSegmentsHandle | None = None
        self._drawn: np.ndarray | None = None

    def show(self, segments: np.ndarray | None) -> None:
        """Draw ``segments`` (k, 2, 3) m; None or none at all removes the handle."""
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
    """The true path (m, 2) as dashes, or None without one."""
    return None if true_path_xy is None else dashed_segments(true_path_xy, z_m=TRUTH_Z_M)


def route_segments(positions_xy: np.ndarray, route_nodes: tuple[int, ...]) -> np.ndarray | None:
    """The route through node ids ``route_nodes`` as a polyline; None for fewer than two."""
    if len(route_nodes) < 2:
        return None
    return polyline_segments(positions_xy[list(route_nodes)], z_m=ROUTE_Z_M)


def ring_segments(xy: tuple[float, float] | None, radius_m: float = 0.8) -> np.ndarray | None:
    """A circle around ``xy`` (the selected node), or None without a selection."""
    if xy is None:
        return None
    segments = ellipse_segments(np.eye(2) * radius_m**2, z_m=0.2, segments=32)
    segments[:, :, :2] += np.asarray(xy)
    return segments


class RobotLayer:
    """The robot's pose as a red chevron (made at the first pose, removed without one)."""

    def __init__(self, scene: viser.SceneApi, length_m: float = 2.4, root: str = "/map") -> None:
        self.scene, self.length_m, self.root = scene, length_m, root
        self.frame: viser.FrameHandle | None = None
        self.pose: tuple[float, float, float] | None = None

    def update(self, pose: tuple[float, float, float] | None) -> None:
        """Put the chevron at ``pose`` (x m, y m, theta rad); None removes it."""
        self.pose = pose
        if pose is None:
            if self.frame is not None:
                self.frame.remove()
            self.frame = None
            return
        if self.frame is None:
            self.frame = self.scene.add_frame(f"{self.root}/robot", show_axes=False)
            self.scene.add_mesh_simple(
                f"{self.root}/robot/arrow",
                *arrow_mesh(self.length_m),
                color=palette.ROBOT,
                side="double",
                position=(0.0, 0.0, 1.2),
                cast_shadow=False,
            )
        self.frame.position = (pose[0], pose[1], 0.0)
        self.frame.wxyz = yaw_wxyz(pose[2])

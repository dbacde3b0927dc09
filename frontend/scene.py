"""The map scene: one particle's semantic graph drawn top-down on the ground plane.

``MapScene.update`` takes a snapshot (plus the engine nodes' local maps for the occupancy
grid) and brings the viser scene up to date in place: layers keep their handles and touch
only what changed. The grid, the costliest layer, is redrawn at most every
``grid_interval_s``; ``flush`` draws a pending one. Safe to call from any thread.

A scene belongs to one browser (``client.scene``, ``client.camera``): its camera frames the
map once, reframes when the map outgrows the view, and with ``follow`` keeps the robot in
the middle of the map area.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from threading import RLock

import numpy as np
import viser

from core.mapping.local_maps import LocalMap
from core.mapping.occupancy import occupancy_grid
from core.mapping.snapshot import ParticleSnapshot, Snapshot
from frontend import colours as palette
from frontend.map_layers import (
    EdgeLayer,
    GridLayer,
    LineLayer,
    RobotLayer,
    ring_segments,
    route_segments,
    truth_segments,
)
from frontend.node_layers import NodeLayer, PieLayer
from frontend.region_labels import RegionLabelLayer

CLICK_RADIUS_M = 2.0
LAYERS = ("grid", "edges", "pies", "regions", "truth")  # what a reviewer may hide
NO_PARTICLE = ParticleSnapshot(index=0, weight=1.0, nodes=(), edges=())
CANVAS_ASPECT = 1.55  # width / height of a typical browser canvas
MAP_SHARE = 0.7  # the GUI panel floats over the right of the canvas; the map keeps left of it
PANEL_PX = 400  # the panel's width at control_width="large"
FIELD_OF_VIEW_RAD = 75.0 * np.pi / 180.0


class MapScene:
    """Top-down map of the selected particle: grid, edges, nodes, ellipses, pies, names."""

    def __init__(
        self,
        scene: viser.SceneApi,
        camera: viser.CameraHandle | None = None,
        colours: palette.LabelColours | None = None,
        grid_resolution_m: float = 0.1,
        grid_interval_s: float = 1.0,
    ) -> None:
        self.camera, self.follow = camera, False
        self.colours = colours or palette.LabelColours()
        self.grid_resolution_m, self.grid_interval_s = grid_resolution_m, grid_interval_s
        self.node_click_listeners: list[Callable[[int], None]] = []
        self.particle: ParticleSnapshot | None = None
        self.route_nodes: tuple[int, ...] = ()
        self.selected: int | None = None
        self._lock = RLock()
        # Group frames first: hiding one hides its layer (viser hides a frame's children).
        self.layers = {name: scene.add_frame(f"/map/{name}", show_axes=False) for name in LAYERS}
        self.grid = GridLayer(scene, self._clicked_ground)
        self.edges = EdgeLayer(scene)
        self.nodes = NodeLayer(scene, self.select)
        self.pies = PieLayer(scene)
        self.regions = RegionLabelLayer(scene)
        self.truth = LineLayer(scene, "/map/truth/path", palette.TRUE_PATH, 2.0)
        self.route = LineLayer(scene, "/map/route", palette.ROUTE, 5.0)
        self.ring = LineLayer(scene, "/map/selection", palette.SELECTION, 4.0)
        self.robot = RobotLayer(scene)
        self._grid_source: tuple[np.ndarray, Sequence[LocalMap]] | None = None
        self._gridded_poses: np.ndarray | None = None
        self._grid_time = -np.inf
        self._framed_extent: np.ndarray | None = None
        self._followed: tuple[float, float] | None = None
        self._framed_view: tuple[float, float, float] | None = None

    def update(
        self,
        snapshot: Snapshot,
        local_maps: Sequence[LocalMap] | None,
        particle_index: int | None = None,
        true_path_xy: np.ndarray | None = None,
        robot_pose: tuple[float, float, float] | None = None,
    ) -> None:
        """Show particle ``particle_index`` (default: the top particle) of ``snapshot``.

        ``local_maps[k]`` is node k's local map (``engine.nodes[k].local_map``);
        ``true_path_xy`` (m, 2) is drawn dashed; ``robot_pose`` (x, y, theta) defaults to
        the newest node's pose.
        """
        with self._lock:
            if not snapshot.particles:  # before the first node: an empty map
                particle_index, snapshot = None, replace(snapshot, particles=(NO_PARTICLE,))
                self.grid.clear()
                self._grid_source, self._gridded_poses = None, None
            particle = (
                snapshot.top if particle_index is None else snapshot.particles[particle_index]
            )
            self.colours.add(snapshot.vocabulary)
            labels = particle.most_likely_labels()
            poses = particle.poses()
            self.nodes.update(particle.nodes, labels, self.colours)
            self.edges.update(poses[:, :2], particle.edges)
            self.pies.update(particle.nodes, self.colours)
            self.regions.update(particle)
            self.truth.show(truth_segments(true_path_xy))
            newest = tuple(poses[-1]) if len(poses) else None
            self.robot.update(robot_pose if robot_pose is not None else newest)
            self.particle = particle
            self._redraw_marks()
            if local_maps is not None and len(poses):
                self._grid_source = (poses, local_maps)
                self._draw_grid(force=False)
            self._frame(poses[:, :2])
            if self.follow and self.robot.pose is not None:
                self._follow(self.robot.pose)

    def show_layer(self, name: str, visible: bool) -> None:
        """Show or hide one of ``LAYERS``."""
        self.layers[name].visible = visible

    def forget(self) -> None:
        """A different map comes next (another session): drop the selection and the
        route, frame the next map afresh."""
        with self._lock:
            self.selected, self.route_nodes = None, ()
            self._framed_extent, self._followed = None, None
            self._grid_source, self._gridded_poses = None, None
            self._redraw_marks()

    def flush(self) -> None:
        """Draw the grid if an update left it stale."""
        with self._lock:
            self._draw_grid(force=True)

    def show_route(self, route_nodes: Sequence[int]) -> None:
        """Highlight a path of node ids (empty: clear it)."""
        with self._lock:
            self.route_nodes = tuple(route_nodes)
            self._redraw_marks()

    def select(self, node_id: int | None) -> None:
        """Ring a node and tell the listeners (the node inspector)."""
        with self._lock:
            self.selected = node_id
            self._redraw_marks()
            listeners = list(self.node_click_listeners)
        if node_id is not None:
            for listener in listeners:
                listener(node_id)

    def registry(self) -> dict:
        """Counts of what is drawn and how many handles were ever made (tests, diagnostics)."""
        with self._lock:
            return {
                "nodes": len(self.nodes.items),
                "nodes_created": self.nodes.created,
                "nodes_removed": self.nodes.removed,
                "edges": {kind: len(keys) for kind, keys in self.edges.keys.items()},
                "edge_handles_created": self.edges.created,
                "pies": len(self.pies.items),
                "pies_created": self.pies.created,
                "regions": sorted(key.split("#")[0] for key in self.regions.handles),
                "grid_created": self.grid.created,
            }

    def _redraw_marks(self) -> None:
        positions = self.particle.poses()[:, :2] if self.particle else np.zeros((0, 2))
        in_map = [k for k in self.route_nodes if k < len(positions)]
        self.route.show(route_segments(positions, tuple(in_map)))
        chosen = self.selected
        self.ring.show(
            ring_segments(
                tuple(positions[chosen]) if chosen is not None and chosen < len(positions) else None
            )
        )

    def _draw_grid(self, force: bool) -> None:
        if self._grid_source is None:
            return
        poses, local_maps = self._grid_source
        n = min(len(poses), len(local_maps))
        if n == 0 or not self._grid_stale(poses[:n]):
            return
        if not force and time.monotonic() - self._grid_time < self.grid_interval_s:
            return
        self.grid.update(occupancy_grid(poses[:n], local_maps[:n], self.grid_resolution_m))
        self._gridded_poses, self._grid_time = poses[:n].copy(), time.monotonic()

    def _grid_stale(self, poses: np.ndarray) -> bool:
        drawn = self._gridded_poses
        return (
            drawn is None
            or drawn.shape != poses.shape
            or float(np.abs(drawn[:, :2] - poses[:, :2]).max(initial=0.0)) > 0.05
        )

    def _clicked_ground(self, x: float, y: float) -> None:
        particle = self.particle
        if particle is None or not particle.nodes:
            return
        distances = np.linalg.norm(particle.poses()[:, :2] - (x, y), axis=1)
        nearest = int(np.argmin(distances))
        if distances[nearest] <= CLICK_RADIUS_M:
            self.select(particle.nodes[nearest].id)

    def _frame(self, positions_xy: np.ndarray) -> None:
        """Look straight down at the map; reframe the reset view when the map outgrows it."""
        if not len(positions_xy):
            return
        extent = np.concatenate([positions_xy.min(axis=0) - 5, positions_xy.max(axis=0) + 5])
        if self.grid.extent is not None:
            x0, x1, y0, y1 = self.grid.extent
            extent = np.concatenate(
                [np.minimum(extent[:2], (x0, y0)), np.maximum(extent[2:], (x1, y1))]
            )
        framed, view = self._framed_extent, view_of(self.camera)
        if (
            framed is not None
            and view == self._framed_view
            and (extent[:2] >= framed[:2] - 4).all()
            and (extent[2:] <= framed[2:] + 4).all()
        ):
            return
        self._framed_extent, self._framed_view = extent, view
        if self.camera is not None and not self.follow:
            self.camera.position, self.camera.look_at = top_down_camera(extent, *view)

    def _follow(self, pose: tuple[float, float, float]) -> None:
        """Keep the camera's height and slide it over the robot (when it moved 0.5 m)."""
        xy = (float(pose[0]), float(pose[1]))
        last = self._followed
        if self.camera is None or (last is not None and np.hypot(*np.subtract(xy, last)) < 0.5):
            return
        self._followed = xy
        extent = np.array([xy[0] - 15, xy[1] - 15, xy[0] + 15, xy[1] + 15])
        self.camera.position, self.camera.look_at = top_down_camera(extent, *view_of(self.camera))


def view_of(camera: viser.CameraHandle | None) -> tuple[float, float, float]:
    """(aspect, map share, vertical fov rad) of a browser's canvas: measured once the browser
    reported its camera, else typical values. The panel is ``PANEL_PX`` wide at any size."""
    try:
        if camera is None or camera.update_timestamp == 0.0:
            return CANVAS_ASPECT, MAP_SHARE, FIELD_OF_VIEW_RAD
        share = float(np.clip(1.0 - PANEL_PX / camera.image_width, 0.35, 1.0))
        return camera.aspect, share, camera.fov
    except (AssertionError, ZeroDivisionError):
        return CANVAS_ASPECT, MAP_SHARE, FIELD_OF_VIEW_RAD


def top_down_camera(
    extent: np.ndarray,
    aspect: float = CANVAS_ASPECT,
    map_share: float = MAP_SHARE,
    fov_rad: float = FIELD_OF_VIEW_RAD,
) -> tuple[np.ndarray, np.ndarray]:
    """Camera position and target that show (x_min, y_min, x_max, y_max) from above, in
    the left ``map_share`` of a canvas of ``aspect`` (width / height)."""
    centre = (extent[:2] + extent[2:]) / 2
    width, height = extent[2:] - extent[:2]
    seen_height = max(height, width / (aspect * map_share))
    altitude = 1.02 * seen_height / (2 * np.tan(fov_rad / 2))
    target = np.array([centre[0] + (0.5 - map_share / 2) * aspect * seen_height, centre[1], 0.0])
    # A hair south of vertical keeps +y up on screen with the scene's +z up direction.
    return target + (0.0, -0.01 * altitude, altitude), target

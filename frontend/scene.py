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

from collections.abc import Callable, Sequence
from dataclasses import replace
from threading import RLock

import numpy as np
import viser

from core.mapping.local_maps import LocalMap
from core.mapping.snapshot import ParticleSnapshot, Snapshot
from frontend import colours as palette
from frontend.camera import MARGIN_M, around, look, top_down_camera, union, view_of
from frontend.map_layers import (
    EdgeLayer,
    GridLayer,
    LineLayer,
    RobotLayer,
    ring_segments,
    route_segments,
    truth_segments,
)
from frontend.node_layers import NodeLayer, PieLayer, tooltip
from frontend.region_labels import RegionLabelLayer

CLICK_RADIUS_M = 2.0
# What a reviewer may hide, each a group frame under the scene's root except the ellipses
# (they hang under their node's frame): toggle name -> group frame (None: the ellipses).
LAYERS: dict[str, str | None] = {
    "grid": "grid",
    "ellipses": None,
    "pies": "pies",
    "place names": "regions",
    "truth": "truth",
    "temporal edges": "edges/temporal",
    "metric edges": "edges/metric",
    "semantic edges": "edges/semantic",
}
NO_PARTICLE = ParticleSnapshot(index=0, weight=1.0, nodes=(), edges=())


class MapScene:
    """Top-down map of the selected particle: grid, edges, nodes, ellipses, pies, names."""

    def __init__(
        self,
        scene: viser.SceneApi,
        camera: viser.CameraHandle | None = None,
        colours: palette.LabelColours | None = None,
        grid_resolution_m: float = 0.1,
        grid_interval_s: float = 1.0,
        root: str = "/map",
    ) -> None:
        """``root``: the scene-tree frame the map hangs under; a second pane (the side-by-side
        run) uses another root and is moved beside the first with ``place``. A scene without
        ``camera`` never moves one (the first pane frames both)."""
        self.camera, self.follow, self.root = camera, False, root
        self.colours = colours or palette.LabelColours()
        self.node_click_listeners: list[Callable[[int], None]] = []
        self.particle: ParticleSnapshot | None = None
        self.route_nodes: tuple[int, ...] = ()
        self.selected: int | None = None
        self._lock = RLock()
        # Group frames first: hiding one hides its layer (viser hides a frame's children).
        self.origin = scene.add_frame(root, show_axes=False)
        self.offset_xy = (0.0, 0.0)  # where this pane's map origin sits in the world
        self.layers = {
            group: scene.add_frame(f"{root}/{group}", show_axes=False)
            for group in LAYERS.values()
            if group is not None
        }
        self.grid = GridLayer(scene, self._clicked_ground, root)
        self.grid.resolution_m, self.grid.interval_s = grid_resolution_m, grid_interval_s
        self.edges = EdgeLayer(scene, root)
        self.nodes = NodeLayer(scene, self.select, root)
        self.pies = PieLayer(scene, root)
        self.regions = RegionLabelLayer(scene, root)
        self.truth = LineLayer(scene, f"{root}/truth/path", palette.TRUE_PATH, 2.0)
        self.route = LineLayer(scene, f"{root}/route", palette.ROUTE, 5.0)
        self.ring = LineLayer(scene, f"{root}/selection", palette.SELECTION, 4.0)
        self.robot = RobotLayer(scene, root=root)
        self.title = scene.add_label(f"{root}/title", "", anchor="bottom-left", visible=False)
        # The clicked node's tooltip (viser reports clicks on scene nodes, not hovers).
        self.tip = scene.add_label(f"{root}/tip", "", anchor="bottom-left", visible=False)
        self.beside: Callable[[], np.ndarray | None] = lambda: None  # the other pane's extent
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
                self.grid.source, self.grid.gridded_poses = None, None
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
                self.grid.source = (poses, local_maps)
                self.grid.refresh(force=False)
            self._frame()
            self._place_title()
            if self.follow and self.robot.pose is not None:
                self._follow(self.robot.pose)

    def show_layer(self, name: str, visible: bool) -> None:
        """Show or hide one of ``LAYERS``."""
        group = LAYERS[name]
        if group is None:
            self.nodes.show_ellipses(visible)
        else:
            self.layers[group].visible = visible

    def show_title(self, text: str) -> None:
        """A caption over the map's top-left corner ("" hides it): which run a pane shows."""
        with self._lock:
            self.title.text, self.title.visible = text, bool(text)
            self._place_title()

    def place(self, offset_xy: tuple[float, float], visible: bool = True) -> None:
        """Put this pane's map origin at ``offset_xy`` in the world (a side-by-side pane)."""
        with self._lock:
            self.offset_xy = (float(offset_xy[0]), float(offset_xy[1]))
            self.origin.position = (*self.offset_xy, 0.0)
            self.origin.visible = visible

    def extent(self) -> np.ndarray | None:
        """What this pane covers in the world: (x_min, y_min, x_max, y_max), nodes with a
        margin and the grid; None before its first node."""
        particle = self.particle
        if particle is None or not particle.nodes:
            return None
        xy = particle.poses()[:, :2]
        extent = np.concatenate([xy.min(axis=0) - MARGIN_M, xy.max(axis=0) + MARGIN_M])
        if self.grid.extent is not None and self.grid.handle is not None:
            x0, x1, y0, y1 = self.grid.extent
            extent = union(extent, np.array([x0, y0, x1, y1]))
        assert extent is not None
        return extent + np.tile(self.offset_xy, 2)

    def fit(self) -> None:
        """Frame the whole map (both panes side by side) now; stops following the robot."""
        with self._lock:
            self.follow, self._framed_extent = False, None
            self._frame()

    def focus(self, xy: tuple[float, float]) -> None:
        """Look at ``xy`` (this pane's map frame) from close by; stops following the robot."""
        with self._lock:
            self.follow = False
            look(self.camera, around((xy[0] + self.offset_xy[0], xy[1] + self.offset_xy[1])))

    def forget(self) -> None:
        """A different map comes next (another session): drop the selection and the
        route, frame the next map afresh."""
        with self._lock:
            self.selected, self.route_nodes = None, ()
            self._framed_extent, self._followed = None, None
            self.grid.source, self.grid.gridded_poses = None, None
            self._redraw_marks()

    def flush(self) -> None:
        """Draw the grid if an update left it stale."""
        with self._lock:
            self.grid.refresh(force=True)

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
            nodes, edges, pies = self.nodes, self.edges, self.pies
            return {
                "nodes": len(nodes.items),
                "nodes_created": nodes.created,
                "nodes_removed": nodes.removed,
                "edges": {kind: len(keys) for kind, keys in edges.keys.items()},
                "edge_handles_created": edges.created,
                "pies": len(pies.items),
                "pies_created": pies.created,
                "regions": sorted(key.split("#")[0] for key in self.regions.handles),
                "grid_created": self.grid.created,
            }

    def _redraw_marks(self) -> None:
        positions = self.particle.poses()[:, :2] if self.particle else np.zeros((0, 2))
        in_map = [k for k in self.route_nodes if k < len(positions)]
        self.route.show(route_segments(positions, tuple(in_map)))
        chosen = self.selected
        at = tuple(positions[chosen]) if chosen is not None and chosen < len(positions) else None
        self.ring.show(ring_segments(at))
        self.tip.visible = at is not None
        if at is not None and self.particle is not None and chosen is not None:
            self.tip.text = tooltip(self.particle, chosen)
            self.tip.position = (at[0] + 0.9, at[1] + 0.3, 0.3)

    def _place_title(self) -> None:
        extent = self.extent()
        if extent is not None and self.title.visible:
            x0, _, _, y1 = extent - np.tile(self.offset_xy, 2)
            self.title.position = (x0, y1 + 1.0, 0.3)

    def _clicked_ground(self, x: float, y: float) -> None:
        particle = self.particle
        if particle is None or not particle.nodes:
            return
        x, y = x - self.offset_xy[0], y - self.offset_xy[1]
        distances = np.linalg.norm(particle.poses()[:, :2] - (x, y), axis=1)
        nearest = int(np.argmin(distances))
        if distances[nearest] <= CLICK_RADIUS_M:
            self.select(particle.nodes[nearest].id)

    def _frame(self) -> None:
        """Look straight down at the map (and the pane beside it); reframe the reset view
        when the map outgrows it or the canvas changed."""
        extent = union(self.extent(), self.beside())
        if extent is None:
            return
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
        """Keep the camera over the robot (when it moved 0.5 m)."""
        xy = (float(pose[0]) + self.offset_xy[0], float(pose[1]) + self.offset_xy[1])
        last = self._followed
        if self.camera is None or (last is not None and np.hypot(*np.subtract(xy, last)) < 0.5):
            return
        self._followed = xy
        look(self.camera, around(xy))

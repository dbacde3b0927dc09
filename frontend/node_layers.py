"""Per-node glyphs of the map: markers with 1-sigma ellipses, label pie charts, region names.

Each layer keeps one entry per node id and touches a handle only when what it shows has
changed beyond a tolerance, so a 300-node map costs a few messages per update, not a
rebuild. ``created`` and ``removed`` count handles for tests and diagnostics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import viser

from core.mapping.snapshot import NodeSnapshot, ParticleSnapshot
from frontend import colours as palette
from frontend.geometry import ellipse_axes, ellipse_segments, pie_wedges, yaw_wxyz

POSE_TOLERANCE_M = 0.02
HEADING_TOLERANCE_RAD = 0.01
SIGMA_TOLERANCE = 0.05  # relative change of an ellipse axis
SHARE_TOLERANCE = 0.02
MARKER_RADIUS_M = 0.3
NODE_Z_M, PIE_Z_M = 0.15, 0.5
PIE_RADIUS_M = 0.9
PIE_GAP_M = 2.3 * PIE_RADIUS_M  # pie centres closer than this would overlap
PIE_OFFSET_M = 1.7  # pies sit this far "up" the map (+y) from their node, with a stalk


def _moved(old: tuple[float, float, float] | None, new: tuple[float, float, float]) -> bool:
    if old is None:
        return True
    heading = abs((new[2] - old[2] + np.pi) % (2 * np.pi) - np.pi)
    return bool(
        np.hypot(new[0] - old[0], new[1] - old[1]) > POSE_TOLERANCE_M
        or heading > HEADING_TOLERANCE_RAD
    )


def _sigmas(covariance: tuple[tuple[float, ...], ...]) -> tuple[float, float, float] | None:
    xy = np.asarray(covariance, dtype=float)[:2, :2]
    return None if not np.isfinite(xy).all() else ellipse_axes(xy)


def _sigmas_changed(
    old: tuple[float, float, float] | None, new: tuple[float, float, float] | None
) -> bool:
    if old is None or new is None:
        return old is not new
    scale = max(old[0], 1e-3)
    return bool(
        abs(new[0] - old[0]) > SIGMA_TOLERANCE * scale
        or abs(new[1] - old[1]) > SIGMA_TOLERANCE * scale
        or abs(new[2] - old[2]) > 0.05
    )


@dataclass
class NodeItem:
    frame: viser.FrameHandle
    marker: viser.IcosphereHandle
    ellipse: viser.LineSegmentsHandle | None = None
    pose: tuple[float, float, float] | None = None
    colour: tuple[int, int, int] | None = None
    sigmas: tuple[float, float, float] | None = None


class NodeLayer:
    """A frame per node at its mean pose; a marker coloured by label and its ellipse."""

    def __init__(
        self, scene: viser.SceneApi, on_click: Callable[[int], None], root: str = "/map"
    ) -> None:
        self.scene, self.on_click, self.root = scene, on_click, root
        self.ellipses_visible = True
        self.items: dict[int, NodeItem] = {}
        self.created = self.removed = 0

    def update(
        self,
        nodes: tuple[NodeSnapshot, ...],
        labels: list[str | None],
        colours: palette.LabelColours,
    ) -> None:
        """Place, colour and outline every node (``labels``: its likeliest); drop the gone."""
        for node, label in zip(nodes, labels):
            item = self.items.get(node.id) or self._add(node.id)
            self._place(item, node.pose)
            self._paint(item, colours.colour(label), label is not None)
            self._outline(item, node)
        for gone in set(self.items) - {node.id for node in nodes}:
            self.items.pop(gone).frame.remove()
            self.removed += 1

    def _add(self, node_id: int) -> NodeItem:
        frame = self.scene.add_frame(f"{self.root}/nodes/{node_id}", show_axes=False)
        marker = self.scene.add_icosphere(
            f"{self.root}/nodes/{node_id}/marker",
            MARKER_RADIUS_M,
            palette.UNLABELLED,
            subdivisions=2,
            position=(0.0, 0.0, NODE_Z_M),
            cast_shadow=False,
        )
        marker.on_click(lambda _event, k=node_id: self.on_click(k))
        self.created += 1
        self.items[node_id] = item = NodeItem(frame, marker)
        return item

    def _place(self, item: NodeItem, pose: tuple[float, float, float]) -> None:
        if _moved(item.pose, pose):
            item.frame.position = (pose[0], pose[1], 0.0)
            item.frame.wxyz = yaw_wxyz(pose[2])
            item.pose = pose

    def _paint(self, item: NodeItem, colour: tuple[int, int, int], labelled: bool) -> None:
        if colour != item.colour:
            item.marker.color = colour
            item.marker.scale = 1.4 if labelled else 1.0
            item.colour = colour

    def _outline(self, item: NodeItem, node: NodeSnapshot) -> None:
        sigmas = _sigmas(node.covariance)
        if not _sigmas_changed(item.sigmas, sigmas):
            return
        item.sigmas = sigmas
        if sigmas is None:
            if item.ellipse is not None:
                item.ellipse.visible = False
            return
        # The covariance is in the node frame, and so is this outline: the frame's yaw
        # rotates it into the world.
        segments = ellipse_segments(np.asarray(node.covariance)[:2, :2], z_m=0.05)
        if item.ellipse is None:
            item.ellipse = self.scene.add_line_segments(
                f"{self.root}/nodes/{node.id}/ellipse",
                segments,
                palette.ELLIPSE,
                thickness=1.0,
                thickness_units="screen",
                visible=self.ellipses_visible,
            )
        else:
            item.ellipse.points = segments
            item.ellipse.visible = self.ellipses_visible

    def show_ellipses(self, visible: bool) -> None:
        """Show or hide every node's 1-sigma ellipse (they live under the node frames)."""
        self.ellipses_visible = visible
        for item in self.items.values():
            if item.ellipse is not None and item.sigmas is not None:
                item.ellipse.visible = visible


@dataclass
class PieItem:
    frame: viser.FrameHandle
    wedges: list[viser.MeshHandle] = field(default_factory=list)
    shares: dict[str, float] = field(default_factory=dict)
    xy: tuple[float, float] | None = None


class PieLayer:
    """A pie chart of the label distribution above every node language contributed to."""

    def __init__(self, scene: viser.SceneApi, root: str = "/map") -> None:
        self.scene, self.root = scene, root
        self.items: dict[int, PieItem] = {}
        self.created = self.removed = 0

    def update(self, nodes: tuple[NodeSnapshot, ...], colours: palette.LabelColours) -> None:
        """A pie per informative node that has room (``spaced_pies``), redrawn when its
        shares move; drop the others."""
        informative = spaced_pies(nodes)
        for node in informative:
            item = self.items.get(node.id) or self._add(node.id)
            xy = (node.pose[0], node.pose[1])
            if (
                item.xy is None
                or np.hypot(xy[0] - item.xy[0], xy[1] - item.xy[1]) > POSE_TOLERANCE_M
            ):
                item.frame.position = (xy[0], xy[1] + PIE_OFFSET_M, PIE_Z_M)
                item.xy = xy
            if _shares_changed(item.shares, node.labels):
                self._draw(node.id, item, node.labels, colours)
        for gone in set(self.items) - {node.id for node in informative}:
            self.items.pop(gone).frame.remove()
            self.removed += 1

    def _add(self, node_id: int) -> PieItem:
        frame = self.scene.add_frame(f"{self.root}/pies/{node_id}", show_axes=False)
        stalk = np.array(
            [
                [
                    [0.0, -PIE_OFFSET_M + MARKER_RADIUS_M, -PIE_Z_M + NODE_Z_M],
                    [0.0, -PIE_RADIUS_M, 0.0],
                ]
            ]
        )
        self.scene.add_line_segments(
            f"{self.root}/pies/{node_id}/stalk",
            stalk,
            (40, 40, 40),
            thickness=1.5,
            thickness_units="screen",
        )
        self.scene.add_mesh_simple(
            f"{self.root}/pies/{node_id}/rim",
            *_disc(PIE_RADIUS_M * 1.08),
            color=(40, 40, 40),
            side="double",
            cast_shadow=False,
            position=(0.0, 0.0, -0.02),
        )
        self.created += 1
        self.items[node_id] = item = PieItem(frame)
        return item

    def _draw(
        self, node_id: int, item: PieItem, shares: dict[str, float], colours: palette.LabelColours
    ) -> None:
        for wedge in item.wedges:
            wedge.remove()
        item.wedges = [
            self.scene.add_mesh_simple(
                f"{self.root}/pies/{node_id}/wedge_{k}",
                vertices,
                faces,
                color=colours.colour(label),
                side="double",
                flat_shading=True,
                cast_shadow=False,
            )
            for k, (label, vertices, faces) in enumerate(pie_wedges(shares, PIE_RADIUS_M))
        ]
        item.shares = dict(shares)


def spaced_pies(nodes: tuple[NodeSnapshot, ...], gap_m: float = PIE_GAP_M) -> list[NodeSnapshot]:
    """The informative nodes whose pies do not overlap, the most heard first.

    Greedy: nodes by the language they received (sum of Δα), each kept when its pie centre
    is ``gap_m`` from every kept one; a corridor of nodes 1 m apart gets a pie every
    ``gap_m`` instead of a pinwheel. Returned in node order.
    """
    informative = [node for node in nodes if node.informative]
    order = sorted(informative, key=lambda n: (-sum(n.label_counts.values()), n.id))
    kept: list[NodeSnapshot] = []
    for node in order:
        x, y = node.pose[0], node.pose[1]
        if all(np.hypot(x - k.pose[0], y - k.pose[1]) >= gap_m for k in kept):
            kept.append(node)
    return sorted(kept, key=lambda n: n.id)


def _shares_changed(old: dict[str, float], new: dict[str, float]) -> bool:
    if set(old) != set(new):
        return True
    return any(abs(new[label] - old[label]) > SHARE_TOLERANCE for label in new)


def _disc(radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    _, vertices, faces = pie_wedges({"": 1.0}, radius_m)[0]
    return vertices, faces


def tooltip(particle: ParticleSnapshot, node_id: int) -> str:
    """What a clicked node says beside it: its id, likeliest labels and time."""
    if node_id >= len(particle.nodes):
        return f"node {node_id}"
    node = particle.nodes[node_id]
    best = sorted(node.labels.items(), key=lambda item: -item[1])[:2] if node.informative else []
    said = ", ".join(f"{label} {p:.0%}" for label, p in best) or "no language"
    return f"node {node_id} · {said} · t {node.t:.0f} s"

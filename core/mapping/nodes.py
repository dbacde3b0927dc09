"""Places: a node every ``node_spacing_m`` of travel, each with its local map.

The node builder turns the tour's message stream into finished nodes. Node k starts at
the first scan after the robot has travelled ``spacing`` since node k-1 started; it owns
the scans (and utterances) that arrive while it is current, and is *finished* (handed to
the engine) when node k+1 starts. Its pose is the pose at its first scan, from the
builder's pose source: the front end's corrected trajectory (``core.mapping.front_end``),
or raw odometry (``NoFrontEnd``). Each scan is placed with its own laser geometry when it
carries one (``scan.laser``), else the header's. Nodes are values shared by every
particle: only their poses differ between particles.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from core.config import EngineConfig
from core.mapping.front_end import FrontEnd, NoFrontEnd, PoseSource
from core.mapping.local_maps import (
    LocalMap,
    beam_directions,
    beam_returns_base,
    local_map_from_points,
)
from core.se2 import compose, inverse
from core.tours.format import (
    LaserGeometry,
    Message,
    OdometryMessage,
    ScanMessage,
    TourHeader,
    UtteranceMessage,
)

DEFAULT_SPACING_M = 2.0  # when neither the config nor the tour's header sets a spacing

_Directions = tuple[np.ndarray, np.ndarray]  # a laser's beams: (cos, sin), each (beams,)


@dataclass(frozen=True)
class Node:
    """A finished place: id, start time, pose (odometry or corrected), local map, what was
    said there; ``step_covariance`` is the pose source's tangent covariance of this node
    relative to the previous one (None: use the odometry model)."""

    id: int
    t: float
    t_due: float
    T_odom_node: np.ndarray
    local_map: LocalMap
    utterances: tuple[UtteranceMessage, ...] = ()
    travelled_m: float = 0.0
    scan_t: tuple[float, ...] = ()
    T_node_scans: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    step_covariance: np.ndarray | None = None


@dataclass
class _OpenNode:
    t: float
    T_odom_node: np.ndarray
    travelled_m: float
    step_covariance: np.ndarray | None = None
    scans: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    scan_t: list[float] = field(default_factory=list)
    utterances: list[UtteranceMessage] = field(default_factory=list)
    T_node_odom: np.ndarray = field(init=False)  # the inverse, for every scan's between()

    def __post_init__(self) -> None:
        self.T_node_odom = inverse(self.T_odom_node)


class NodeBuilder:
    """Consumes messages, yields finished nodes (``feed``), and the last one (``finish``)."""

    def __init__(
        self,
        laser: LaserGeometry,
        spacing_m: float,
        max_range_m: float,
        poses: PoseSource | None = None,
    ) -> None:
        self.laser = laser
        self.spacing_m = spacing_m
        self.local_range_m = max_range_m
        self.poses: PoseSource = NoFrontEnd() if poses is None else poses
        # per laser geometry: its beams' directions and mount, the same for all its scans
        self._geometries: dict[LaserGeometry, tuple[_Directions, np.ndarray]] = {}
        self._latest_odom: OdometryMessage | None = None  # read when a scan has none
        self._last_xy: np.ndarray | None = None
        self._travelled_m = 0.0
        self._open: _OpenNode | None = None
        self._pending: list[UtteranceMessage] = []
        self._next_id = 0

    def drop_unheard(self, utterance: UtteranceMessage) -> bool:
        """Take back words not yet in a finished node (undo); whether they were there."""
        for waiting in (self._open.utterances if self._open else [], self._pending):
            for k, candidate in enumerate(waiting):
                if candidate is utterance:
                    del waiting[k]
                    return True
        return False

    def feed(self, message: Message) -> Iterator[Node]:
        """Take one message; yields the node it finishes, if any."""
        if isinstance(message, OdometryMessage):
            self._latest_odom = message
        elif isinstance(message, UtteranceMessage):
            (self._open.utterances if self._open else self._pending).append(message)
        elif isinstance(message, ScanMessage):
            yield from self._scan(message)

    def _scan(self, scan: ScanMessage) -> Iterator[Node]:
        reading = scan.odom or self._latest_odom
        if reading is None:
            return  # no odometry yet: the scan cannot be placed
        odom = np.array([reading.x, reading.y, reading.theta])
        points_base = self._points_base(scan)
        pose = self.poses.correct(odom, points_base)
        if self._last_xy is not None:
            self._travelled_m += float(np.hypot(*(pose[:2] - self._last_xy)))
        self._last_xy = pose[:2]
        if self._open is None or self._travelled_m - self._open.travelled_m >= self.spacing_m:
            step_covariance = None if self._open is None else self.poses.segment_covariance()
            finished = self._close(t_due=scan.t)
            if finished is not None:
                yield finished
            self.poses.start_segment()
            self._open = _OpenNode(
                scan.t, pose, self._travelled_m, step_covariance, utterances=self._pending
            )
            self._pending = []
        T_node_scan = compose(self._open.T_node_odom, pose)  # between(T_odom_node, pose)
        self._open.scans.append((points_base, T_node_scan))
        self._open.scan_t.append(scan.t)

    def _points_base(self, scan: ScanMessage) -> np.ndarray:
        """The scan's returns (k, 2) in the base frame, with the scan's own geometry;
        missing and max-range returns are no points."""
        laser = scan.geometry(self.laser)
        if laser not in self._geometries:
            mount = np.array([laser.mount.x, laser.mount.y, laser.mount.theta])
            self._geometries[laser] = (beam_directions(laser.beam_angles_rad()), mount)
        directions, mount = self._geometries[laser]
        max_range_m = min(self.local_range_m, laser.range_max)
        return beam_returns_base(scan.ranges_m(laser.range_max), directions, mount, max_range_m)

    def _close(self, t_due: float) -> Node | None:
        if self._open is None:
            return None
        node = Node(
            id=self._next_id,
            t=self._open.t,
            t_due=t_due,
            T_odom_node=self._open.T_odom_node,
            local_map=local_map_from_points(self._open.scans),
            utterances=tuple(self._open.utterances),
            travelled_m=self._open.travelled_m,
            scan_t=tuple(self._open.scan_t),
            T_node_scans=np.array([T for _, T in self._open.scans]).reshape(-1, 3),
            step_covariance=self._open.step_covariance,
        )
        self._next_id += 1
        self._open = None
        return node

    def finish(self) -> Node | None:
        """The node open at the end of the tour, finished now."""
        return self._close(t_due=math.inf)


def node_builder(header: TourHeader, config: EngineConfig) -> NodeBuilder:
    """The node builder an engine with ``config`` uses on this tour, front end included:
    the engine's own, or a replay's worker process (``core.evaluation.node_stream``)."""
    poses: PoseSource = (
        FrontEnd(config.front_end, config.matcher, config.odometry)
        if config.front_end.enabled
        else NoFrontEnd()
    )
    spacing_m = config.node_spacing_m or header.node_spacing_m or DEFAULT_SPACING_M
    return NodeBuilder(header.laser, spacing_m, config.local_map_max_range_m, poses)

"""Ground truth of a tour, lined up with the engine's nodes, for the metrics.

Reads a tour's ``true_pose`` and ``true_relation`` messages and its region map, and gives
per node: its true pose, whether its local map can be matched (outdoors it may be empty),
and the region it lies in.

A node's true pose is read at its *reference scan*: the first of its scans that has a true
pose at exactly that scan's time. A simulated tour has one at every scan, so that is the
node's first scan. A real tour's reference (a corrected log) covers only some scans, so it
may be a later scan of the node: the metrics then compare the estimated pose of that scan
(node pose composed with the scan's pose in the node, ``T_node_reference``) with its true
pose, and ``node_poses`` moves the true pose back to the node's first scan the same way.
A node none of whose scans has a true pose takes the nearest one in time and is not
``referenced``: the topology metrics use it, ATE and the loop-closure check do not.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from core.language.lexicon import canonical_label
from core.mapping.nodes import Node
from core.se2 import compose, inverse
from core.tours.format import Message, Region, TourHeader, TruePoseMessage, TrueRelationMessage
from core.tours.io import TourReader

MATCHABLE_POINTS = 10


@dataclass(frozen=True)
class GroundTruth:
    header: TourHeader
    node_poses: np.ndarray
    matchable: np.ndarray
    node_regions: tuple[Region | None, ...]
    relations: tuple[tuple[float, float, np.ndarray], ...]
    true_path_xy: np.ndarray
    reach_m: float
    referenced: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    reference_poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    T_node_reference: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def node_xy(self) -> np.ndarray:
        """True node positions, shape (n, 2)."""
        return self.node_poses[:, :2]

    @property
    def has_poses(self) -> bool:
        return len(self.true_path_xy) > 0

    @staticmethod
    def canonical_label(region: Region) -> str:
        """The label as the parser writes it (canonical: lower case, synonyms merged)."""
        return canonical_label(region.label)


class TruthRecorder:
    """Collects a tour's ground-truth messages as they stream past, so a replay reads the
    file once for the engine and the metrics alike."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.poses: list[tuple[float, float, float]] = []
        self.relations: list[tuple[float, float, np.ndarray]] = []

    def feed(self, message: Message) -> None:
        if isinstance(message, TruePoseMessage):
            self.times.append(message.t)
            self.poses.append((message.x, message.y, message.theta))
        elif isinstance(message, TrueRelationMessage):
            self.relations.append(
                (message.t1, message.t2, np.array([message.dx, message.dy, message.dtheta]))
            )

    def merge(self, other: TruthRecorder) -> None:
        """Take in what ``other`` collected (a replay's worker process read the file)."""
        self.times.extend(other.times)
        self.poses.extend(other.poses)
        self.relations.extend(other.relations)

    def ground_truth(self, header: TourHeader, nodes: list[Node], reach_m: float) -> GroundTruth:
        """Ground truth for these nodes (true poses may be absent).

        ``reach_m``: how far apart two nodes may be and still see common structure (twice
        the local maps' range); an edge between nodes farther apart is false.
        """
        path = np.array(self.poses).reshape(-1, 3)
        referenced, reference_poses, T_node_reference = self._references(nodes, path)
        node_poses = np.array(
            [compose(T, inverse(T_node)) for T, T_node in zip(reference_poses, T_node_reference)]
        ).reshape(-1, 3)
        regions = tuple(
            region_at(header.regions, pose[:2]) if self.times else None for pose in node_poses
        )
        matchable = np.array([len(n.local_map) >= MATCHABLE_POINTS for n in nodes], dtype=bool)
        return GroundTruth(
            header,
            node_poses,
            matchable,
            regions,
            tuple(self.relations),
            path[:, :2],
            reach_m,
            referenced,
            reference_poses,
            T_node_reference,
        )

    def _references(
        self, nodes: list[Node], path: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per node: has a reference scan; true pose there (n, 3); T_node_reference (n, 3)."""
        referenced = np.zeros(len(nodes), dtype=bool)
        poses, T_node = np.zeros((len(nodes), 3)), np.zeros((len(nodes), 3))
        if not self.times:
            return referenced, poses, T_node
        at_time = {t: k for k, t in enumerate(self.times)}
        times = np.array(self.times)
        for n, node in enumerate(nodes):
            k = next((k for k, t in enumerate(node.scan_t) if t in at_time), None)
            if k is not None:
                referenced[n], poses[n] = True, path[at_time[node.scan_t[k]]]
                T_node[n] = node.T_node_scans[k]
            else:
                poses[n] = path[int(np.argmin(np.abs(times - node.t)))]
        return referenced, poses, T_node


def read_ground_truth(path: str | Path, nodes: list[Node], reach_m: float) -> GroundTruth:
    """Ground truth of the tour file at ``path`` for these nodes (see ``TruthRecorder``)."""
    recorder = TruthRecorder()
    with TourReader(path) as reader:
        for message in reader:
            recorder.feed(message)
        return recorder.ground_truth(reader.header, nodes, reach_m)


def region_at(regions: list[Region], xy: np.ndarray) -> Region | None:
    """The first region whose polygon contains the point, or None."""
    for region in regions:
        contour = np.asarray(region.polygon, dtype=np.float32).reshape(-1, 1, 2)
        if cv2.pointPolygonTest(contour, (float(xy[0]), float(xy[1])), False) >= 0:
            return region
    return None

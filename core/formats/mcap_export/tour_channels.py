"""Tour messages as Foxglove messages (plain JSON-ready dicts), topic by topic.

* ``/scan`` foxglove.LaserScan in frame ``laser`` (a scan with its own mount in
  ``laser_1``, ``laser_2``...); a missing return is written as range 0, which viewers
  draw at the sensor (JSON has no infinity; the exact ranges are on the tour channel).
* ``/tf`` foxglove.FrameTransforms: odom -> base_link for every odometry message, and
  base_link -> laser* when a mount is first seen.
* ``/odom`` foxglove.PoseInFrame (odom), ``/true_pose`` foxglove.PoseInFrame (world),
  ``/utterance`` foxglove.Log (the words as the message, ``name`` typed or speech).
Relations have no Foxglove counterpart; they stay on the tour channel only.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

from core.tours.format import LaserGeometry, Message, Pose2, ScanMessage, TourHeader

NS_PER_S = 1_000_000_000
LOG_INFO = 2


def time_of(t_s: float) -> dict[str, int]:
    """A Foxglove timestamp {sec, nsec}; tour times before 0 are written as 0."""
    ns = max(round(t_s * NS_PER_S), 0)
    return {"sec": ns // NS_PER_S, "nsec": ns % NS_PER_S}


def pose_of(x: float, y: float, theta: float) -> dict[str, Any]:
    """A planar pose as a Foxglove Pose (z 0, rotation about z)."""
    return {
        "position": {"x": x, "y": y, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)},
    }


def _transform(t_s: float, parent: str, child: str, pose: Pose2) -> dict[str, Any]:
    full = pose_of(pose.x, pose.y, pose.theta)
    return {
        "timestamp": time_of(t_s),
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": full["position"],
        "rotation": full["orientation"],
    }


def _laser_scan(message: ScanMessage, laser: LaserGeometry, frame: str) -> dict[str, Any]:
    last = laser.angle_min + laser.angle_increment * (laser.beam_count - 1)
    return {
        "timestamp": time_of(message.t),
        "frame_id": frame,
        "pose": pose_of(0.0, 0.0, 0.0),
        "start_angle": laser.angle_min,
        "end_angle": last,
        "ranges": [0.0 if r is None else r for r in message.ranges],
        "intensities": [],
    }


class TourChannels:
    """Turns a tour's messages into (topic, schema name, message) triples, in order."""

    def __init__(self, header: TourHeader) -> None:
        self.header = header
        self.frames: dict[Pose2, str] = {}

    def _laser_frame(self, t_s: float, mount: Pose2) -> Iterator[tuple[str, str, dict]]:
        if mount not in self.frames:
            frame = self.frames[mount] = "laser" if not self.frames else f"laser_{len(self.frames)}"
            edge = _transform(t_s, "base_link", frame, mount)
            yield "/tf", "foxglove.FrameTransforms", {"transforms": [edge]}

    def messages(self, message: Message) -> Iterator[tuple[str, str, dict[str, Any]]]:
        """The Foxglove messages of one tour message (none for a relation)."""
        t_s = message.t
        yield from self._laser_frame(t_s, self.header.laser.mount)
        if message.type == "scan":
            laser = message.geometry(self.header.laser)
            yield from self._laser_frame(t_s, laser.mount)
            yield (
                "/scan",
                "foxglove.LaserScan",
                _laser_scan(message, laser, self.frames[laser.mount]),
            )
        elif message.type == "odometry":
            pose = Pose2(x=message.x, y=message.y, theta=message.theta)
            edge = _transform(t_s, "odom", "base_link", pose)
            yield "/tf", "foxglove.FrameTransforms", {"transforms": [edge]}
            in_odom = {"timestamp": time_of(t_s), "frame_id": "odom"}
            yield (
                "/odom",
                "foxglove.PoseInFrame",
                in_odom | {"pose": pose_of(pose.x, pose.y, pose.theta)},
            )
        elif message.type == "true_pose":
            in_world = {"timestamp": time_of(t_s), "frame_id": "world"}
            true = pose_of(message.x, message.y, message.theta)
            yield "/true_pose", "foxglove.PoseInFrame", in_world | {"pose": true}
        elif message.type == "utterance":
            yield (
                "/utterance",
                "foxglove.Log",
                {
                    "timestamp": time_of(t_s),
                    "level": LOG_INFO,
                    "message": message.text,
                    "name": message.source,
                    "file": "",
                    "line": 0,
                },
            )

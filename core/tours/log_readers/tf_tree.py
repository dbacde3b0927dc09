"""The fixed part of a recording's tf tree, on the ground plane: where the laser sits on the
robot (T_base_laser), found by chaining ``/tf_static`` (and unchanging ``/tf``) transforms.

Each edge is T_parent_child as tf publishes it; a lookup walks the tree from one frame to
the other in either direction, inverting edges walked child to parent. The first value
heard of an edge is kept: mounts do not move, and robot_state_publisher republishes the
same value. The moving edge odom -> base is not a mount; readers take it as odometry and
leave it out of this tree (``add`` skips it when told the odometry frames).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from core.errors import TourFormatError
from core.se2 import compose, inverse
from core.tours.format import Pose2
from core.tours.log_readers.ros_messages import PlanarTransform

IDENTITY = np.zeros(3)


class FrameTree:
    """Planar transforms between frames; ``lookup(a, b)`` is T_a_b."""

    def __init__(self, moving: tuple[str, str] | None = None) -> None:
        self.moving = moving  # (odom frame, base frame): odometry, never a mount
        self._edges: dict[str, dict[str, np.ndarray]] = {}

    @property
    def frames(self) -> list[str]:
        """Every frame named by an edge, sorted."""
        return sorted(self._edges)

    def add(self, transform: PlanarTransform) -> bool:
        """Keep the first value of an edge; False if the edge is already known or moves."""
        parent, child = transform.parent, transform.child
        if (parent, child) == self.moving or child in self._edges.get(parent, {}):
            return False
        pose = transform.pose
        T_parent_child = np.array([pose.x, pose.y, pose.theta])
        self._edges.setdefault(parent, {})[child] = T_parent_child
        self._edges.setdefault(child, {})[parent] = inverse(T_parent_child)
        return True

    def lookup(self, target: str, source: str) -> np.ndarray | None:
        """T_target_source (the pose of ``source`` in ``target``), or None if not connected."""
        if target == source:
            return IDENTITY.copy()
        seen = {target}
        queue: deque[tuple[str, np.ndarray]] = deque([(target, IDENTITY)])
        while queue:
            frame, T_target_frame = queue.popleft()
            for neighbour, T_frame_neighbour in self._edges.get(frame, {}).items():
                if neighbour in seen:
                    continue
                T_target_neighbour = compose(T_target_frame, T_frame_neighbour)
                if neighbour == source:
                    return T_target_neighbour
                seen.add(neighbour)
                queue.append((neighbour, T_target_neighbour))
        return None

    def mount(self, base_frame: str, laser_frame: str, where: str) -> Pose2:
        """T_base_laser as a Pose2; TourFormatError (naming ``where`` and the frames heard)
        when tf does not connect the two."""
        found = self.lookup(base_frame, laser_frame)
        if found is None:
            heard = ", ".join(self.frames) or "no tf frames at all"
            raise TourFormatError(
                where,
                None,
                f"tf has no transform from {base_frame!r} to the laser frame {laser_frame!r} "
                f"(frames heard: {heard}); record /tf_static, or give the mount with "
                "--laser-mount X Y THETA",
            )
        x, y, theta = (float(v) + 0.0 for v in found)  # no -0.0
        return Pose2(x=x, y=y, theta=theta)

"""ROS messages as tour values: the fields of decoded LaserScan, Odometry, TFMessage, String
and PoseStamped objects turned into the project's planar poses, geometries and texts.

The functions read attributes only (``msg.header.stamp.sec``, ``msg.pose.pose.orientation``),
so they take whatever object a decoder gives: rosbags' message dataclasses from a ROS 1 bag,
a ROS 2 bag, an MCAP file or a Foxglove bridge alike. Type names are normalized to the
ROS 2 spelling (``sensor_msgs/msg/LaserScan``); ROS 1's ``sensor_msgs/LaserScan`` maps to it.

Planar projection (REP-103, x forward, y left): a 3D pose keeps its x and y and its yaw,
the rotation about z (``yaw_rad``), as a 2D LIDAR on a ground robot sees the world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from core.tours.format import LaserGeometry, Pose2

LASER_SCAN = "sensor_msgs/msg/LaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
STRING = "std_msgs/msg/String"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
POSE_WITH_COVARIANCE_STAMPED = "geometry_msgs/msg/PoseWithCovarianceStamped"
TRUTH_TYPES = (POSE_STAMPED, POSE_WITH_COVARIANCE_STAMPED, ODOMETRY)
NS_PER_S = 1_000_000_000


def normalized_type(name: str) -> str:
    """``sensor_msgs/LaserScan`` (ROS 1) -> ``sensor_msgs/msg/LaserScan`` (ROS 2 spelling)."""
    parts = name.strip().split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name.strip()


def stamp_s(stamp: Any) -> float:
    """A ``builtin_interfaces/Time`` (or ROS 1 time) in seconds."""
    return float(stamp.sec) + float(stamp.nanosec) / NS_PER_S


def header_time_s(msg: Any, record_time_ns: int) -> float:
    """The message's header stamp in seconds; the record time when the stamp is zero
    (publishers that never fill it in)."""
    stamp = msg.header.stamp
    if stamp.sec == 0 and stamp.nanosec == 0:
        return record_time_ns / NS_PER_S
    return stamp_s(stamp)


def yaw_rad(q: Any) -> float:
    """Rotation about z of a unit quaternion (x, y, z, w), radians in (-pi, pi]."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def planar_pose(position: Any, orientation: Any) -> Pose2:
    """A ``geometry_msgs`` position + orientation (or translation + rotation) projected on
    the ground plane."""
    return Pose2(x=float(position.x), y=float(position.y), theta=yaw_rad(orientation))


def odometry_pose(msg: Any) -> Pose2:
    """``nav_msgs/Odometry``: T_odom_base, the base's pose in the odometry frame."""
    return planar_pose(msg.pose.pose.position, msg.pose.pose.orientation)


def truth_pose(msg: Any, msgtype: str) -> Pose2:
    """A reference pose of the robot base: PoseStamped, PoseWithCovarianceStamped or Odometry."""
    if msgtype == POSE_STAMPED:
        return planar_pose(msg.pose.position, msg.pose.orientation)
    return planar_pose(msg.pose.pose.position, msg.pose.pose.orientation)


@dataclass(frozen=True)
class PlanarTransform:
    """One ``geometry_msgs/TransformStamped`` on the ground plane: T_parent_child."""

    t_s: float
    parent: str
    child: str
    pose: Pose2


def frame_name(frame_id: str) -> str:
    """A tf frame id without the leading slash ROS 1 allowed (``/base_link`` = ``base_link``)."""
    return frame_id.strip().lstrip("/")


def transforms(msg: Any) -> list[PlanarTransform]:
    """The transforms of a ``tf2_msgs/TFMessage`` (``/tf`` or ``/tf_static``)."""
    return [
        PlanarTransform(
            t_s=stamp_s(item.header.stamp),
            parent=frame_name(item.header.frame_id),
            child=frame_name(item.child_frame_id),
            pose=planar_pose(item.transform.translation, item.transform.rotation),
        )
        for item in msg.transforms
    ]


def scan_geometry(msg: Any, mount: Pose2) -> LaserGeometry:
    """A LaserScan's own beam layout (angle_min, angle_increment, beam count, range limits)
    with the laser's mount T_base_laser. float32 fields are widened as they are."""
    return LaserGeometry(
        mount=mount,
        angle_min=float(msg.angle_min),
        angle_increment=float(msg.angle_increment),
        beam_count=len(msg.ranges),
        range_min=max(float(msg.range_min), 0.0),
        range_max=float(msg.range_max),
    )


def scan_ranges_m(msg: Any) -> np.ndarray:
    """A LaserScan's ranges as float64 metres, shape (beam_count,); inf/NaN kept as they are
    (``no_returns_as_null`` turns them, and readings outside the limits, into null)."""
    return np.asarray(msg.ranges, dtype=float)


def utterance_text(msg: Any) -> str:
    """The words of a ``std_msgs/String`` (any message with a ``data`` string field)."""
    return str(msg.data).strip()

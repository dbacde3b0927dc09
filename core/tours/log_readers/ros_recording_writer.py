"""A tour written as a ROS recording, with the real writers: a ROS 1 bag (``rosbags``), a ROS
2 bag of sqlite3 or MCAP storage (``rosbags``), or a plain MCAP file of CDR or ROS 1
messages (``mcap``). What ``RosLog`` reads back, so a tour survives the trip; and how a robot-side
tool (a bridge test, a demo) gets ROS data from a sample tour.

Topics: ``/scan`` (LaserScan, frame ``laser``; a missing return is +inf, REP-117),
``/odom`` (Odometry, odom -> base_link) or, with ``odometry_on="tf"``, ``/tf`` transforms
odom -> base_link instead, ``/tf_static`` (base_link -> laser: the header's mount; a scan
with its own mount gets its own frame ``laser_1``, ``laser_2``...), ``/speech`` (String)
and ``/ground_truth`` (PoseStamped in ``map``). Relations are not written (ROS has no such
message). Times: each message's header stamp and record time are its tour time, which must
be >= 0.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from core.errors import TourFormatError
from core.tours.format import LaserGeometry, Message, Pose2, TourHeader
from core.tours.log_readers.ros_messages import (
    LASER_SCAN,
    NS_PER_S,
    ODOMETRY,
    POSE_STAMPED,
    STRING,
    TF_MESSAGE,
)

SCAN_TOPIC, ODOM_TOPIC, SPEECH_TOPIC, TRUTH_TOPIC = "/scan", "/odom", "/speech", "/ground_truth"
TF_TOPIC, TF_STATIC_TOPIC = "/tf", "/tf_static"
TOPIC_TYPES = {
    SCAN_TOPIC: LASER_SCAN,
    ODOM_TOPIC: ODOMETRY,
    SPEECH_TOPIC: STRING,
    TRUTH_TOPIC: POSE_STAMPED,
    TF_TOPIC: TF_MESSAGE,
    TF_STATIC_TOPIC: TF_MESSAGE,
}
OdometryOn = Literal["topic", "tf"]


@dataclass(frozen=True)
class RosRecord:
    """One message to write: topic, type (ROS 2 spelling), time (ns), message object."""

    topic: str
    msgtype: str
    time_ns: int
    msg: Any


class RosMessageFactory:
    """Builds rosbags message objects of one typestore (ROS 1 Noetic or ROS 2 Humble)."""

    def __init__(self, store: Typestore, ros1: bool) -> None:
        self.store, self.ros1 = store, ros1
        self.types = store.types

    def header(self, t_s: float, frame_id: str) -> Any:
        sec = math.floor(t_s)
        stamp = self.types["builtin_interfaces/msg/Time"](
            sec=sec, nanosec=min(round((t_s - sec) * NS_PER_S), NS_PER_S - 1)
        )
        cls = self.types["std_msgs/msg/Header"]
        return cls(seq=0, stamp=stamp, frame_id=frame_id) if self.ros1 else cls(stamp, frame_id)

    def _quaternion(self, theta: float) -> Any:
        q = self.types["geometry_msgs/msg/Quaternion"]
        return q(x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))

    def pose(self, x: float, y: float, theta: float) -> Any:
        point = self.types["geometry_msgs/msg/Point"](x=x, y=y, z=0.0)
        return self.types["geometry_msgs/msg/Pose"](point, self._quaternion(theta))

    def scan(self, t_s: float, frame: str, laser: LaserGeometry, ranges: list) -> Any:
        values = np.array([np.inf if r is None else r for r in ranges], dtype=np.float32)
        last = laser.angle_min + laser.angle_increment * (laser.beam_count - 1)
        return self.types[LASER_SCAN](
            header=self.header(t_s, frame),
            angle_min=laser.angle_min,
            angle_max=last,
            angle_increment=laser.angle_increment,
            time_increment=0.0,
            scan_time=0.0,
            range_min=laser.range_min,
            range_max=laser.range_max,
            ranges=values,
            intensities=np.zeros(0, dtype=np.float32),
        )

    def odometry(self, t_s: float, x: float, y: float, theta: float) -> Any:
        covariance = np.zeros(36, dtype=np.float64)
        with_covariance = self.types["geometry_msgs/msg/PoseWithCovariance"]
        pose = with_covariance(self.pose(x, y, theta), covariance)
        vector = self.types["geometry_msgs/msg/Vector3"]
        twist = self.types["geometry_msgs/msg/Twist"](vector(0.0, 0.0, 0.0), vector(0.0, 0.0, 0.0))
        moving = self.types["geometry_msgs/msg/TwistWithCovariance"](twist, covariance.copy())
        return self.types[ODOMETRY](self.header(t_s, "odom"), "base_link", pose, moving)

    def transforms(self, t_s: float, edges: list[tuple[str, str, Pose2]]) -> Any:
        items = []
        for parent, child, p in edges:
            translation = self.types["geometry_msgs/msg/Vector3"](x=p.x, y=p.y, z=0.0)
            transform = self.types["geometry_msgs/msg/Transform"](
                translation, self._quaternion(p.theta)
            )
            stamped = self.types["geometry_msgs/msg/TransformStamped"]
            items.append(stamped(self.header(t_s, parent), child, transform))
        return self.types[TF_MESSAGE](transforms=items)

    def string(self, text: str) -> Any:
        return self.types[STRING](data=text)

    def pose_stamped(self, t_s: float, x: float, y: float, theta: float) -> Any:
        return self.types[POSE_STAMPED](self.header(t_s, "map"), self.pose(x, y, theta))


def ros_records(
    header: TourHeader,
    messages: Iterable[Message],
    factory: RosMessageFactory,
    odometry_on: OdometryOn = "topic",
) -> Iterator[RosRecord]:
    """The tour as ROS messages in time order (mounts first, on /tf_static)."""
    mounts: dict[Pose2, str] = {header.laser.mount: "laser"}
    started = False
    for message in messages:
        t_s = message.t
        if t_s < 0:
            raise TourFormatError(None, None, f"{message.type} at t={t_s}: ROS times are >= 0")
        ns = round(t_s * NS_PER_S)
        if not started:
            edge = ("base_link", "laser", header.laser.mount)
            yield RosRecord(TF_STATIC_TOPIC, TF_MESSAGE, ns, factory.transforms(t_s, [edge]))
            started = True
        if message.type == "scan":
            laser = message.geometry(header.laser)
            if laser.mount not in mounts:
                frame = mounts[laser.mount] = f"laser_{len(mounts)}"
                edge = ("base_link", frame, laser.mount)
                yield RosRecord(TF_STATIC_TOPIC, TF_MESSAGE, ns, factory.transforms(t_s, [edge]))
            msg = factory.scan(t_s, mounts[laser.mount], laser, message.ranges)
            yield RosRecord(SCAN_TOPIC, LASER_SCAN, ns, msg)
        elif message.type == "odometry" and odometry_on == "tf":
            edge = ("odom", "base_link", Pose2(x=message.x, y=message.y, theta=message.theta))
            yield RosRecord(TF_TOPIC, TF_MESSAGE, ns, factory.transforms(t_s, [edge]))
        elif message.type == "odometry":
            msg = factory.odometry(t_s, message.x, message.y, message.theta)
            yield RosRecord(ODOM_TOPIC, ODOMETRY, ns, msg)
        elif message.type == "utterance":
            yield RosRecord(SPEECH_TOPIC, STRING, ns, factory.string(message.text))
        elif message.type == "true_pose":
            msg = factory.pose_stamped(t_s, message.x, message.y, message.theta)
            yield RosRecord(TRUTH_TOPIC, POSE_STAMPED, ns, msg)


def _records(
    tour: str | Path, factory: RosMessageFactory, odometry_on: OdometryOn
) -> Iterator[RosRecord]:
    from core.tours.io import TourReader

    with TourReader(tour) as reader:
        yield from ros_records(reader.header, reader, factory, odometry_on)


def write_ros1_bag(tour: str | Path, out: str | Path, odometry_on: OdometryOn = "topic") -> int:
    """A tour as a ROS 1 bag (Noetic types); the count of messages written."""
    from rosbags.rosbag1 import Writer

    store = _store(ros1=True)
    factory = RosMessageFactory(store, ros1=True)
    written = 0
    with Writer(Path(out)) as writer:
        connections: dict[str, Any] = {}
        for record in _records(tour, factory, odometry_on):
            if record.topic not in connections:
                connections[record.topic] = writer.add_connection(
                    record.topic, record.msgtype, typestore=store
                )
            data = store.serialize_ros1(record.msg, record.msgtype)
            writer.write(connections[record.topic], record.time_ns, data)
            written += 1
    return written


def write_ros2_bag(
    tour: str | Path,
    out: str | Path,
    storage: Literal["sqlite3", "mcap"] = "sqlite3",
    odometry_on: OdometryOn = "topic",
) -> int:
    """A tour as a ROS 2 bag folder (Humble types, CDR); the count of messages written."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = get_typestore(Stores.ROS2_HUMBLE)
    factory = RosMessageFactory(store, ros1=False)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    written = 0
    with Writer(Path(out), version=Writer.VERSION_LATEST, storage_plugin=plugin) as writer:
        connections: dict[str, Any] = {}
        for record in _records(tour, factory, odometry_on):
            if record.topic not in connections:
                connections[record.topic] = writer.add_connection(
                    record.topic, record.msgtype, typestore=store
                )
            data = store.serialize_cdr(record.msg, record.msgtype)
            writer.write(connections[record.topic], record.time_ns, data)
            written += 1
    return written


def _store(ros1: bool) -> Typestore:
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if ros1:  # Noetic's store lacks tf2_msgs (outside ros_comm); its definition is one line
        store.register(
            get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF_MESSAGE)
        )
    return store


def write_ros_mcap(
    tour: str | Path,
    out: str | Path,
    encoding: Literal["cdr", "ros1"] = "cdr",
    odometry_on: OdometryOn = "topic",
) -> int:
    """A tour as a plain MCAP file (``mcap``'s writer) of CDR messages with ``ros2msg``
    schemas (ROS 2 profile), or ROS 1 messages with ``ros1msg`` schemas; messages written."""
    from mcap.writer import Writer

    ros1 = encoding == "ros1"
    store = _store(ros1)
    factory = RosMessageFactory(store, ros1=ros1)
    written = 0
    with Path(out).open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros1" if ros1 else "ros2", library="semantic-maps")
        channels: dict[str, int] = {}
        for record in _records(tour, factory, odometry_on):
            if record.topic not in channels:
                definition, _ = store.generate_msgdef(record.msgtype, ros_version=1 if ros1 else 2)
                name = record.msgtype.replace("/msg/", "/") if ros1 else record.msgtype
                schema_encoding = "ros1msg" if ros1 else "ros2msg"
                schema = writer.register_schema(name, schema_encoding, definition.encode())
                channels[record.topic] = writer.register_channel(record.topic, encoding, schema)
            data = bytes(
                store.serialize_ros1(record.msg, record.msgtype)
                if ros1
                else store.serialize_cdr(record.msg, record.msgtype)
            )
            writer.add_message(channels[record.topic], record.time_ns, data, record.time_ns)
            written += 1
        writer.finish()
    return written

"""Decoded ROS messages, topic by topic, as tour records: the one conversion that both a
recording (``ros_log.RosLog``) and a live Foxglove bridge (``app.clients.bridge``) use.

A ``RosConverter`` knows which topic plays which role (scans, odometry, utterances, truth,
tf), the odometry frames and how to find the laser's mount. It turns:
* a LaserScan into a scan at its header stamp with its own beam layout; the first scan's
  layout is the header's ``laser``, and a scan that differs carries its own. Ranges that are
  inf, NaN, below range_min or at or beyond range_max are null, the rest rounded to 0.1 mm;
* an Odometry into odometry; a truth pose into ``true_pose``; a String into an utterance
  (``speech``) at the record time;
* a TFMessage into edges of its ``FrameTree`` (mounts), and, when there is no odometry
  topic, its odom -> base transforms into odometry.
A message whose fields do not fit raises TourFormatError naming its topic and index.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

from pydantic import ValidationError

from core.tours.format import (
    LaserGeometry,
    OdometryMessage,
    Pose2,
    ScanMessage,
    TruePoseMessage,
    UtteranceMessage,
)
from core.tours.log_readers.records import LogRecord, ReadStats, no_returns_as_null
from core.tours.log_readers.ros_messages import (
    NS_PER_S,
    PlanarTransform,
    frame_name,
    header_time_s,
    odometry_pose,
    scan_geometry,
    scan_ranges_m,
    transforms,
    truth_pose,
    utterance_text,
)
from core.tours.log_readers.ros_recordings import RosMessage, decode_error
from core.tours.log_readers.ros_topics import TopicChoice
from core.tours.log_readers.tf_tree import FrameTree

RANGE_DECIMALS = 4
FIELD_ERRORS = (AttributeError, TypeError, ValueError, ValidationError)
MountOf = Callable[[str], Pose2]  # laser frame -> T_base_laser (raises if unknown)


class RosConverter:
    """ROS messages of chosen topics -> (time, LogRecord) pairs, not yet time-ordered."""

    def __init__(
        self,
        choice: TopicChoice,
        tree: FrameTree,
        mount_of: MountOf,
        stats: ReadStats,
        where: str | Path,
        laser: LaserGeometry | None = None,
    ) -> None:
        self.choice, self.tree, self.mount_of = choice, tree, mount_of
        self.stats, self.where = stats, where
        self.laser = laser  # the header's; the first scan's unless given

    def error(self, message: RosMessage, error: Exception) -> Exception:
        """The error that names a message's topic and index."""
        return decode_error(Path(self.where), message.topic, message.index, message.msgtype, error)

    def geometry(self, message: RosMessage) -> LaserGeometry:
        """A LaserScan's own layout with the mount of its frame."""
        try:
            mount = self.mount_of(frame_name(message.msg.header.frame_id))
            return scan_geometry(message.msg, mount)
        except FIELD_ERRORS as error:
            raise self.error(message, error) from error

    def transforms(self, message: RosMessage) -> list[PlanarTransform]:
        """The transforms of a TFMessage."""
        try:
            return transforms(message.msg)
        except FIELD_ERRORS as error:
            raise self.error(message, error) from error

    def _scan(self, message: RosMessage) -> tuple[float, LogRecord]:
        geometry = self.geometry(message)
        self.laser = self.laser or geometry
        own = None if geometry.matches(self.laser) else geometry
        self.stats.own_geometry_scans += own is not None
        t_s = header_time_s(message.msg, message.time_ns)
        ranges = no_returns_as_null(
            scan_ranges_m(message.msg), geometry, self.stats, decimals=RANGE_DECIMALS
        )
        return t_s, LogRecord(ScanMessage(t=t_s, ranges=ranges, laser=own), message.index)

    def _tf(self, message: RosMessage) -> Iterator[tuple[float, LogRecord]]:
        for item in self.transforms(message):
            self.tree.add(item)
            if self.choice.odometry is None and (item.parent, item.child) == self.tree.moving:
                pose = item.pose
                yield (
                    item.t_s,
                    LogRecord(OdometryMessage(t=item.t_s, x=pose.x, y=pose.y, theta=pose.theta)),
                )

    def _convert(self, message: RosMessage) -> Iterator[tuple[float, LogRecord]]:
        msg, topic = message.msg, message.topic
        if topic == self.choice.scan:
            yield self._scan(message)
        elif topic == self.choice.odometry:
            t_s, pose = header_time_s(msg, message.time_ns), odometry_pose(msg)
            yield t_s, LogRecord(OdometryMessage(t=t_s, x=pose.x, y=pose.y, theta=pose.theta))
        elif topic == self.choice.truth:
            t_s, pose = header_time_s(msg, message.time_ns), truth_pose(msg, message.msgtype)
            yield t_s, LogRecord(TruePoseMessage(t=t_s, x=pose.x, y=pose.y, theta=pose.theta))
        elif topic == self.choice.utterance:
            t_s = message.time_ns / NS_PER_S
            if text := utterance_text(msg):
                yield t_s, LogRecord(UtteranceMessage(t=t_s, text=text, source="speech"))
        elif topic in self.choice.tf:
            yield from self._tf(message)

    def records(self, message: RosMessage) -> list[tuple[float, LogRecord]]:
        """The tour records of one ROS message (none, one, or several for a tf message)."""
        try:
            return list(self._convert(message))
        except FIELD_ERRORS as error:
            raise self.error(message, error) from error

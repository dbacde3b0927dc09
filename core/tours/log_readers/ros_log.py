"""A ROS recording (ROS 1 bag, ROS 2 bag, MCAP file) read as tour records.

The topics are the ones ``ros_topics.choose_topics`` picks (flags, else by type); each
message becomes records through ``ros_tour_messages.RosConverter`` (scans with their own
layout, odometry, utterances, true poses; odometry from tf odom -> base when there is no
odometry topic). The laser's mount T_base_laser comes from tf (``/tf_static`` and fixed
``/tf`` edges, read ahead until the base frame and the scan's ``header.frame_id``
connect), from the base frame (the odometry's ``child_frame_id``, else ``base_frame``);
``laser_mount`` overrides it for recordings without tf.

Time is each message's header stamp (seconds since the epoch, as recorded); messages with
a zero stamp, and strings, take the record time. Records pass through a ``ReorderBuffer``,
since header stamps and record times disagree a little. A message that cannot be decoded
or used raises TourFormatError naming its topic and index among the topic's messages.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from pathlib import Path

from core.tours.format import LaserGeometry, Pose2
from core.tours.log_readers.records import LogRecord, ReadStats, tour_scan_times
from core.tours.log_readers.reorder_buffer import DEFAULT_WINDOW_S, ordered_records
from core.tours.log_readers.ros_messages import frame_name
from core.tours.log_readers.ros_recordings import RosMessage, open_recording
from core.tours.log_readers.ros_topics import TopicChoice, choose_topics
from core.tours.log_readers.ros_tour_messages import RosConverter
from core.tours.log_readers.tf_tree import FrameTree


class RosLog:
    """A ROS recording: ``laser`` at once (first scan + tf), ``records()`` on demand."""

    def __init__(
        self,
        path: str | Path,
        *,
        scan_topic: str | None = None,
        odom_topic: str | None = None,
        utterance_topic: str | None = None,
        truth_topic: str | None = None,
        base_frame: str = "base_link",
        odom_frame: str = "odom",
        laser_mount: Pose2 | None = None,
        reorder_window_s: float = DEFAULT_WINDOW_S,
    ) -> None:
        self.path = Path(path)
        self.recording = open_recording(self.path)
        self.topics = self.recording.topics()
        self.choice: TopicChoice = choose_topics(
            self.topics,
            self.path,
            scan_topic=scan_topic,
            odom_topic=odom_topic,
            utterance_topic=utterance_topic,
            truth_topic=truth_topic,
        )
        self.reorder_window_s = reorder_window_s
        self.laser_mount = laser_mount
        self.stats = ReadStats()
        self.odom_frame, self.base_frame = self._odometry_frames(odom_frame, base_frame)
        first_scan = self._first(self.choice.scan)
        self.laser_frame = frame_name(first_scan.msg.header.frame_id)
        self.tree = FrameTree(moving=(self.odom_frame, self.base_frame))
        self._mounts: dict[str, Pose2] = {}
        self.converter = self._converter()
        self.laser = self.converter.geometry(first_scan)

    def _converter(self, laser: LaserGeometry | None = None) -> RosConverter:
        return RosConverter(self.choice, self.tree, self._mount, self.stats, self.path, laser)

    @property
    def source(self) -> str:
        return f"converted from {self.recording.kind}"

    @property
    def notes(self) -> str:
        mount = self.laser.mount
        how = "given" if self.laser_mount else f"from tf {self.base_frame} -> {self.laser_frame}"
        return (
            f"{self.recording.kind}; {self.choice.describe(self.topics)}; laser mount {how} "
            f"(x {mount.x:g} m, y {mount.y:g} m, theta {mount.theta:g} rad); times are header "
            f"stamps (record times for strings and zero stamps); ranges rounded to 0.1 mm"
        )

    def _first(self, topic: str) -> RosMessage:
        messages = self.recording.messages([topic])
        try:
            return next(messages)
        finally:
            messages.close()

    def _odometry_frames(self, odom_frame: str, base_frame: str) -> tuple[str, str]:
        """(odom frame, base frame): the odometry topic's own frames when there is one."""
        if self.choice.odometry is None:
            return odom_frame, base_frame
        msg = self._first(self.choice.odometry).msg
        return (
            frame_name(msg.header.frame_id) or odom_frame,
            frame_name(msg.child_frame_id) or base_frame,
        )

    def _mount(self, laser_frame: str) -> Pose2:
        """T_base_laser of a scan frame, read from tf until the frames connect."""
        if self.laser_mount is not None:
            return self.laser_mount
        if laser_frame not in self._mounts:
            if self.tree.lookup(self.base_frame, laser_frame) is None:
                self._read_tf_until(laser_frame)
            where = f"{self.path} (topic {self.choice.scan})"
            self._mounts[laser_frame] = self.tree.mount(self.base_frame, laser_frame, where)
        return self._mounts[laser_frame]

    def _read_tf_until(self, laser_frame: str) -> None:
        messages = self.recording.messages(self.choice.tf)
        try:
            for message in messages:
                added = [self.tree.add(t) for t in self.converter.transforms(message)]
                if any(added) and self.tree.lookup(self.base_frame, laser_frame) is not None:
                    return
        finally:
            messages.close()

    def _topics_read(self) -> list[str]:
        chosen = [self.choice.scan, self.choice.odometry, self.choice.utterance]
        chosen.append(self.choice.truth)
        tf = list(self.choice.tf) if self.choice.odometry is None else []
        return [name for name in itertools.chain(chosen, tf) if name is not None]

    def records(self) -> Iterator[LogRecord]:
        """Every record in time order; refills ``stats``."""
        self.stats = ReadStats()
        converter = self._converter(self.laser)
        unordered = (
            pair
            for message in self.recording.messages(self._topics_read())
            for pair in converter.records(message)
        )
        yield from ordered_records(unordered, self.reorder_window_s, self.stats)

    def scan_times(self, wanted: set[float]) -> tuple[dict[float, float], set[float]]:
        """Like ``MrptRawlog.scan_times``: only tour times match (a bag has no ipc times)."""
        return tour_scan_times(self.records(), wanted)

"""The live bridge: a robot's foxglove_bridge (Foxglove WebSocket protocol) into a live
session, as ``semantic-maps bridge ws://ROBOT:8765 --url SERVER [--session ID]``.

The robot side subscribes to the channels that make a tour (``FoxgloveSubscriber``): the
scan, odometry, utterance and truth topics chosen by flag or by type exactly as for a bag
(``ros_topics.choose_topics``, once a LaserScan channel and every flagged topic are
advertised), and every tf topic. Each decoded message becomes tour records through the
same ``RosConverter`` as a recording's, passes through a ``ReorderBuffer`` (header stamps
arrive slightly out of order across topics) and goes to the session through a
``SessionLink``.

The laser's mount comes from tf (foxglove_bridge re-sends latched ``/tf_static`` to a new
subscriber) or ``laser_mount``; scans that arrive before tf connects the base to the laser
are skipped and counted. Without ``session_id`` a live session is created when the first
scan is converted, with that scan's layout as the header's laser; joining a session, every
scan carries its own layout, since that session's header may differ. The robot connection
is retried every ``retry_s`` after a drop (``once``: the bridge ends when the robot closes
instead); at the end the reorder buffer is flushed and the session told ``finish``.
"""

from __future__ import annotations

import asyncio
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.clients.foxglove_ws import SUBPROTOCOLS, FoxgloveSubscriber
from app.clients.session_link import SessionLink
from core.errors import SemanticMapsError, TourFormatError
from core.tours.format import LaserGeometry, Message, Pose2, Provenance, TourHeader
from core.tours.log_readers.records import ReadStats
from core.tours.log_readers.reorder_buffer import ReorderBuffer
from core.tours.log_readers.ros_messages import ODOMETRY, frame_name
from core.tours.log_readers.ros_recordings import RosMessage, TopicInfo
from core.tours.log_readers.ros_topics import TopicChoice, choose_topics
from core.tours.log_readers.ros_tour_messages import RosConverter
from core.tours.log_readers.tf_tree import FrameTree

log = logging.getLogger(__name__)

GENERATOR = "semantic-maps app.clients.bridge (tour format v1)"


class MountPending(Exception):
    """tf does not yet connect the base to this scan's frame."""


@dataclass(frozen=True)
class BridgeOptions:
    """What ``semantic-maps bridge`` is told (topic flags as for ``convert``)."""

    robot_url: str
    server_url: str
    session_id: str | None = None
    token: str | None = None
    topics: dict[str, str] = field(default_factory=dict)  # scan_topic=..., odom_topic=...
    base_frame: str = "base_link"
    odom_frame: str = "odom"
    laser_mount: Pose2 | None = None
    particles: int | None = None
    seed: int | None = None
    name: str = "live"
    once: bool = False
    retry_s: float = 1.0
    reorder_window_s: float = 0.5


@dataclass
class BridgeReport:
    """What one run of the bridge did."""

    session_id: str | None = None
    sent: int = 0
    scans_before_mount: int = 0
    robot_connections: int = 0
    session_reconnects: int = 0
    errors: list[str] = field(default_factory=list)
    undecodable: dict[str, str] = field(default_factory=dict)
    stats: ReadStats = field(default_factory=ReadStats)


class Bridge:
    """One robot into one live session."""

    def __init__(self, options: BridgeOptions) -> None:
        self.options = options
        self.report = BridgeReport(session_id=options.session_id)
        self.subscriber = FoxgloveSubscriber(self.select)
        self.link = SessionLink(options.server_url, options.token, options.retry_s)
        self.tree = FrameTree(moving=(options.odom_frame, options.base_frame))
        self.choice: TopicChoice | None = None
        self.converter: RosConverter | None = None
        self.buffer: ReorderBuffer[Any] = ReorderBuffer(options.reorder_window_s)
        self.pending: list[Message] = []
        self.open = False
        self.stopping = False

    def stop(self) -> None:
        """End after the current robot connection closes, instead of reconnecting (any
        thread: a flag the robot loop reads)."""
        self.stopping = True

    def select(self, topics: dict[str, TopicInfo]) -> set[str]:
        """The topics to subscribe to: tf always; the rest once a scan channel is there."""
        tf = {name for name, info in topics.items() if info.msgtype.endswith("/TFMessage")}
        if missing := [name for name in self.options.topics.values() if name not in topics]:
            log.warning("waiting for the robot to advertise %s", ", ".join(missing))
            return tf  # channels come and go as the robot's nodes start
        if self.choice is None and any(i.msgtype.endswith("/LaserScan") for i in topics.values()):
            self.choice = choose_topics(topics, Path(self.options.robot_url), **self.options.topics)
            self.converter = RosConverter(
                self.choice, self.tree, self._mount, self.report.stats, self.options.robot_url
            )
            log.info("bridge topics: %s", self.choice.describe(topics))
        if self.choice is None:
            return tf
        roles = (self.choice.scan, self.choice.odometry, self.choice.utterance, self.choice.truth)
        return tf | {name for name in roles if name}

    def _mount(self, laser_frame: str) -> Pose2:
        if self.options.laser_mount is not None:
            return self.options.laser_mount
        found = self.tree.lookup(self.tree.moving[1] if self.tree.moving else "", laser_frame)
        if found is None:
            raise MountPending(laser_frame)
        return Pose2(x=float(found[0]), y=float(found[1]), theta=float(found[2]))

    def _header(self, laser: LaserGeometry) -> TourHeader:
        assert self.choice is not None
        notes = f"robot {self.options.robot_url}; {self.choice.describe(self.subscriber.topics())}"
        provenance = Provenance(
            source="live from a Foxglove WebSocket server (foxglove_bridge)",
            generator=GENERATOR,
            notes=notes,
        )
        return TourHeader(
            name=self.options.name,
            laser=laser,
            provenance=provenance,
            license="unspecified (live robot data)",
        )

    async def _open_session(self) -> None:
        if self.options.session_id is None:
            assert self.converter is not None and self.converter.laser is not None
            header = self._header(self.converter.laser)
            await self.link.create(header, self.options.particles, self.options.seed)
        await self.link.connect(self.options.session_id)
        self.report.session_id = self.link.session_id
        self.open = True

    async def _deliver(self, released: list[tuple[float, Any]]) -> None:
        for t_s, record in released:
            message = record.retimed(t_s).message
            laser = self.converter.laser if self.converter else None
            if self.options.session_id and message.type == "scan" and message.laser is None:
                message = message.model_copy(update={"laser": laser})
            self.pending.append(message)
        has_laser = self.converter is not None and self.converter.laser is not None
        if not self.open and (self.options.session_id or has_laser) and self.pending:
            await self._open_session()
        if self.open:
            for message in self.pending:
                await self.link.send(message)
            self.pending = []

    def _frames_from(self, message: RosMessage) -> None:
        """The odometry topic's own frames name the moving tf edge (odom -> base)."""
        if message.msgtype == ODOMETRY and self.choice and message.topic == self.choice.odometry:
            odom = frame_name(message.msg.header.frame_id) or self.options.odom_frame
            base = frame_name(message.msg.child_frame_id) or self.options.base_frame
            self.tree.moving = (odom, base)

    async def _take(self, message: RosMessage) -> None:
        if self.converter is None:
            return
        if self.report.stats.messages["odometry"] == 0:
            self._frames_from(message)
        try:
            pairs = self.converter.records(message)
        except MountPending as pending:
            if not self.report.scans_before_mount:
                log.warning("waiting for tf from the base to the laser frame %s", pending)
            self.report.scans_before_mount += 1
            return
        except TourFormatError as error:  # one bad message does not end a live run
            log.warning("%s", error)
            self.report.stats.count_malformed(str(error))
            return
        for t_s, record in pairs:
            self.report.stats.messages[record.message.type] += 1
            await self._deliver(self.buffer.push(t_s, record))

    async def _robot(self) -> None:
        """Stream from the robot, reconnecting after drops (unless ``once``)."""
        import websockets
        from websockets.exceptions import ConnectionClosed, InvalidHandshake

        connections = -1  # robot connections made before the current outage
        while True:
            try:
                async with websockets.connect(
                    self.options.robot_url, subprotocols=SUBPROTOCOLS, max_size=None
                ) as ws:
                    self.report.robot_connections += 1
                    async for message in self.subscriber.messages(ws):
                        await self._take(message)
                log.warning("the robot at %s closed the connection", self.options.robot_url)
            except (OSError, ConnectionClosed, InvalidHandshake, TimeoutError) as error:
                if self.options.once and self.report.robot_connections == 0:
                    raise SemanticMapsError(
                        f"cannot reach the robot at {self.options.robot_url}: {error}"
                    ) from error
                # the first failure of an outage is news; the retries after it are not
                down = self.report.robot_connections == connections
                (log.debug if down else log.warning)("robot connection: %s", error)
            if self.options.once or self.stopping:
                return
            connections = self.report.robot_connections
            await asyncio.sleep(self.options.retry_s)

    async def run(self) -> BridgeReport:
        """Bridge until the robot closes (``once``) or the task is cancelled."""
        try:
            await self._robot()
            await self._deliver(self.buffer.flush())
            if self.open:
                await self.link.finish()
        finally:
            await self.link.close()
            self.report.sent = self.link.sent
            self.report.session_reconnects = self.link.reconnects
            self.report.errors = list(self.link.errors)
            self.report.undecodable = dict(self.subscriber.undecodable)
            self.report.stats.clamped = self.buffer.clamped
        return self.report

"""The client side of the Foxglove WebSocket protocol (``foxglove.websocket.v1``, which
foxglove_bridge speaks; ``foxglove.sdk.v1`` is the same protocol under the Foxglove SDK's
name): channels as the server advertises them, subscriptions, and decoded messages.

Text frames are JSON with an ``op``: ``serverInfo``, ``advertise`` (channels: id, topic,
encoding, schemaName, schema, schemaEncoding), ``unadvertise`` (channelIds), ``status``.
Binary frames start with an opcode byte; ``0x01`` is message data: subscription id (uint32
LE), receive time (uint64 LE, ns), then the message bytes. The client sends ``subscribe``
({id, channelId} pairs). Messages of ``cdr`` (ROS 2) and ``ros1`` channels are decoded with
the schema text the channel carries (``core.tours.log_readers.ros_schemas``).
"""

from __future__ import annotations

import json
import logging
import struct
from collections import defaultdict
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from websockets.typing import Subprotocol

from core.tours.log_readers.ros_recordings import RosMessage, TopicInfo
from core.tours.log_readers.ros_schemas import DECODE_ERRORS, RosDecoder, RosSchema

if TYPE_CHECKING:
    from websockets.asyncio.client import ClientConnection

log = logging.getLogger(__name__)

SUBPROTOCOLS = [Subprotocol("foxglove.websocket.v1"), Subprotocol("foxglove.sdk.v1")]
MESSAGE_DATA = 0x01
MESSAGE_HEADER = struct.Struct("<BIQ")
DEFAULT_SCHEMA_ENCODING = {"cdr": "ros2msg", "ros1": "ros1msg"}
# chosen topics, given what is advertised now: the topics to subscribe to
Selector = Callable[[dict[str, TopicInfo]], set[str]]


@dataclass(frozen=True)
class Channel:
    """One advertised channel; ``schema`` is None for encodings the ROS decoders cannot read."""

    id: int
    topic: str
    encoding: str
    schema_name: str
    schema: RosSchema | None

    def info(self) -> TopicInfo:
        """The channel as a topic (count -1: a live topic has no count)."""
        msgtype = self.schema.msgtype if self.schema else self.schema_name
        return TopicInfo(self.topic, msgtype, -1, self.encoding)


def parse_channel(data: dict[str, Any]) -> Channel:
    """A channel of an ``advertise`` op."""
    encoding = str(data["encoding"])
    schema_encoding = data.get("schemaEncoding") or DEFAULT_SCHEMA_ENCODING.get(encoding, "")
    name = str(data.get("schemaName", ""))
    text = data.get("schema", "")
    readable = encoding in DEFAULT_SCHEMA_ENCODING and isinstance(text, str)
    schema = RosSchema(name, schema_encoding, text) if readable else None
    return Channel(int(data["id"]), str(data["topic"]), encoding, name, schema)


class FoxgloveSubscriber:
    """Subscribes to the channels ``select`` chooses and yields their decoded messages."""

    def __init__(self, select: Selector) -> None:
        self.select = select
        self.channels: dict[int, Channel] = {}
        self.subscriptions: dict[int, Channel] = {}  # subscription id -> channel
        self.undecodable: dict[str, str] = {}  # topic -> the first decoding error
        self._next_id = 1
        self._decoder = RosDecoder()
        self._counts: dict[str, int] = defaultdict(int)

    def topics(self) -> dict[str, TopicInfo]:
        """The advertised channels as topics, by name."""
        return {c.topic: c.info() for c in self.channels.values()}

    async def _subscribe(self, ws: ClientConnection) -> None:
        wanted = self.select(self.topics())
        subscribed = {c.id for c in self.subscriptions.values()}
        new = [
            c
            for c in self.channels.values()
            if c.topic in wanted and c.id not in subscribed and c.schema
        ]
        if not new:
            return
        pairs = []
        for channel in new:
            self.subscriptions[self._next_id] = channel
            pairs.append({"id": self._next_id, "channelId": channel.id})
            self._next_id += 1
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": pairs}))
        log.info("subscribed to %s", ", ".join(c.topic for c in new))

    async def _on_text(self, ws: ClientConnection, text: str) -> None:
        op = json.loads(text)
        kind = op.get("op")
        if kind == "advertise":
            for data in op.get("channels", []):
                channel = parse_channel(data)
                self.channels[channel.id] = channel
            await self._subscribe(ws)
        elif kind == "unadvertise":
            gone = set(op.get("channelIds", []))
            self.channels = {k: c for k, c in self.channels.items() if k not in gone}
            self.subscriptions = {k: c for k, c in self.subscriptions.items() if c.id not in gone}
        elif kind == "status":
            log.warning("robot server status: %s", op.get("message"))

    def _on_binary(self, frame: bytes) -> RosMessage | None:
        if len(frame) < MESSAGE_HEADER.size or frame[0] != MESSAGE_DATA:
            return None  # time, service responses... not used here
        _, subscription, time_ns = MESSAGE_HEADER.unpack_from(frame)
        channel = self.subscriptions.get(subscription)
        if channel is None or channel.schema is None:
            return None  # unsubscribed while the message was on its way
        index = self._counts[channel.topic]
        self._counts[channel.topic] += 1
        try:
            msg = self._decoder.decode(
                channel.schema, channel.encoding, frame[MESSAGE_HEADER.size :]
            )
        except DECODE_ERRORS as error:
            self.undecodable.setdefault(channel.topic, f"message {index}: {error}")
            log.warning("topic %s message %d does not decode: %s", channel.topic, index, error)
            return None
        return RosMessage(channel.topic, channel.schema.msgtype, index, time_ns, msg)

    async def messages(self, ws: ClientConnection) -> AsyncIterator[RosMessage]:
        """The decoded messages of one connection, until it closes."""
        self.channels, self.subscriptions = {}, {}  # a new connection advertises anew
        async for frame in ws:
            if isinstance(frame, str):
                await self._on_text(ws, frame)
            elif (message := self._on_binary(frame)) is not None:
                yield message

"""A plain MCAP file as a ``Recording``: ``mcap`` reads the records, ``rosbags`` decodes them.

Channels whose message encoding is ``cdr`` (ROS 2) or ``ros1`` are decoded from the schema
the file carries (``ros2msg``, ``ros2idl`` or ``ros1msg`` text), one typestore per schema,
since a ROS 1 and a ROS 2 ``std_msgs/Header`` differ. Other channels (JSON, protobuf) are
listed by ``topics`` with their encoding, so a probe shows them, but are not decoded. A ROS
2 bag whose storage is MCAP is read by ``ros_bags`` instead (it has a ``metadata.yaml``).
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Collection, Generator
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Schema

from core.errors import TourFormatError
from core.tours.log_readers.ros_messages import normalized_type
from core.tours.log_readers.ros_recordings import RosMessage, TopicInfo, decode_error
from core.tours.log_readers.ros_schemas import DECODE_ERRORS, RosDecoder, RosSchema, SchemaError


class McapFile:
    """An MCAP file of ROS 1 or ROS 2 (CDR) messages."""

    kind = "MCAP file"

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._topics: dict[str, TopicInfo] | None = None
        self._decoder = RosDecoder()

    def topics(self) -> dict[str, TopicInfo]:
        """Every channel's topic with its schema name, count and message encoding."""
        if self._topics is None:
            self._topics = self._read_topics()
        return self._topics

    def _read_topics(self) -> dict[str, TopicInfo]:
        try:
            with self.path.open("rb") as stream:
                reader = make_reader(stream)
                summary = reader.get_summary()
                if summary is None:  # no summary section: count by reading
                    channels: dict[int, Any] = {}
                    schemas: dict[int, Schema] = {}
                    counts: Counter[int] = Counter()
                    for schema, channel, _ in reader.iter_messages():
                        channels[channel.id] = channel
                        if schema is not None:
                            schemas[schema.id] = schema
                        counts[channel.id] += 1
                else:
                    channels, schemas = summary.channels, summary.schemas
                    stats = summary.statistics
                    counts = Counter(stats.channel_message_counts if stats else {})
        except (McapError, OSError, ValueError) as error:
            raise TourFormatError(self.path, None, f"cannot read MCAP: {error}") from error
        topics = {}
        for channel in sorted(channels.values(), key=lambda c: c.topic):
            schema = schemas.get(channel.schema_id)
            name = normalized_type(schema.name) if schema is not None else "(no schema)"
            topics[channel.topic] = TopicInfo(
                channel.topic, name, counts[channel.id], channel.message_encoding
            )
        return topics

    def _decode(self, schema: Schema | None, encoding: str, data: bytes) -> tuple[str, Any]:
        if schema is None:
            raise SchemaError("the channel has no schema")
        ros = RosSchema(schema.name, schema.encoding, schema.data.decode("utf-8", "replace"))
        return ros.msgtype, self._decoder.decode(ros, encoding, data)

    def messages(self, topics: Collection[str]) -> Generator[RosMessage, None, None]:
        """Decoded messages of ``topics``, in log-time order."""
        counts: dict[str, int] = defaultdict(int)
        try:
            with self.path.open("rb") as stream:
                for schema, channel, message in make_reader(stream).iter_messages(list(topics)):
                    topic = channel.topic
                    index = counts[topic]
                    counts[topic] += 1
                    try:
                        msgtype, msg = self._decode(schema, channel.message_encoding, message.data)
                    except DECODE_ERRORS as error:
                        name = schema.name if schema is not None else "no schema"
                        raise decode_error(self.path, topic, index, name, error) from error
                    yield RosMessage(topic, msgtype, index, message.log_time, msg)
        except (McapError, OSError) as error:
            raise TourFormatError(self.path, None, f"cannot read MCAP: {error}") from error

"""ROS 1 bags and ROS 2 bags (sqlite3 or MCAP storage) as a ``Recording``, read by rosbags.

``rosbags.highlevel.AnyReader`` opens both: the message types come from the definitions the
bag carries (every ROS 1 bag; ROS 2 bags since Iron), else from the typestore of the ROS
distribution named by ``DEFAULT_STORES``. A bag is opened anew for every pass over it, so
a reader can make a short first pass (the laser, tf) before the full one.
"""

from __future__ import annotations

import struct
from collections import defaultdict
from collections.abc import Collection, Generator
from pathlib import Path

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.typesys import Stores, get_typestore

from core.errors import TourFormatError
from core.tours.log_readers.ros_messages import normalized_type
from core.tours.log_readers.ros_recordings import RosMessage, TopicInfo, decode_error

# the types a ROS 2 bag without its own definitions is decoded with
DEFAULT_STORE = Stores.ROS2_HUMBLE
DECODE_ERRORS = (AnyReaderError, struct.error, ValueError, KeyError, IndexError)


def _storage(folder: Path) -> str:
    kinds = {p.suffix for p in folder.iterdir()}
    return "mcap" if ".mcap" in kinds else "sqlite3" if ".db3" in kinds else "unknown"


class RosBag:
    """A ROS 1 ``.bag`` file or a ROS 2 bag folder."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.ros2 = self.path.is_dir()
        self.kind = f"ROS 2 bag ({_storage(self.path)} storage)" if self.ros2 else "ROS 1 bag"
        self._topics: dict[str, TopicInfo] | None = None

    def _reader(self) -> AnyReader:
        return AnyReader([self.path], default_typestore=get_typestore(DEFAULT_STORE))

    def topics(self) -> dict[str, TopicInfo]:
        """Every topic with its type, message count and serialization."""
        if self._topics is None:
            encoding = "cdr" if self.ros2 else "ros1"
            try:
                with self._reader() as reader:
                    self._topics = {
                        name: TopicInfo(
                            name, normalized_type(info.msgtype or "?"), info.msgcount, encoding
                        )
                        for name, info in sorted(reader.topics.items())
                    }
            except (AnyReaderError, OSError, ValueError, KeyError) as error:
                reason = f"cannot open {self.kind}: {error}"
                raise TourFormatError(self.path, None, reason) from error
        return self._topics

    def messages(self, topics: Collection[str]) -> Generator[RosMessage, None, None]:
        """Decoded messages of ``topics``, in record-time order."""
        counts: dict[str, int] = defaultdict(int)
        try:
            with self._reader() as reader:
                wanted = [c for c in reader.connections if c.topic in topics]
                if not wanted:
                    return
                for connection, time_ns, raw in reader.messages(connections=wanted):
                    topic = connection.topic
                    index = counts[topic]
                    counts[topic] += 1
                    msgtype = normalized_type(connection.msgtype)
                    try:
                        msg = reader.deserialize(raw, connection.msgtype)
                    except DECODE_ERRORS as error:
                        raise decode_error(self.path, topic, index, msgtype, error) from error
                    yield RosMessage(topic, msgtype, index, time_ns, msg)
        except AnyReaderError as error:
            raise TourFormatError(self.path, None, f"cannot read {self.kind}: {error}") from error

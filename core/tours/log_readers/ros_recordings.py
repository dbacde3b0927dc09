"""A ROS recording, whatever holds it: its topics (name, type, count, encoding) and its
decoded messages, one topic subset at a time, in record-time order.

Two kinds implement it: ``ros_bags.RosBag`` (ROS 1 ``.bag`` files and ROS 2 bag folders of
sqlite3 or MCAP storage, through ``rosbags``) and ``mcap_files.McapFile`` (a plain MCAP
file through ``mcap``, its ROS 1 or CDR messages decoded by ``rosbags``' typestore).
``open_recording`` picks one from the path. Message types are in the ROS 2 spelling
(``ros_messages.normalized_type``); each message carries its index among its topic's
messages, counted from 0, which is what errors name.
"""

from __future__ import annotations

from collections.abc import Collection, Generator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from core.errors import TourFormatError

ROS1_SUFFIX = ".bag"
ROS2_STORAGE_SUFFIXES = (".db3", ".mcap")
SUFFIXES = (ROS1_SUFFIX, *ROS2_STORAGE_SUFFIXES)


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a recording: message type (ROS 2 spelling), count and encoding."""

    name: str
    msgtype: str
    count: int  # -1: not known (a live channel)
    encoding: str  # "ros1", "cdr", or what else an MCAP channel says (json, protobuf...)

    @property
    def decodable(self) -> bool:
        """Whether the ROS decoders read it (ROS 1 or CDR serialization)."""
        return self.encoding in ("ros1", "cdr")


@dataclass(frozen=True)
class RosMessage:
    """One decoded message: ``index`` among its topic's messages, ``time_ns`` the record's
    log time (ns since the epoch), ``msg`` the decoded object (rosbags message dataclass)."""

    topic: str
    msgtype: str
    index: int
    time_ns: int
    msg: Any


class Recording(Protocol):
    """What the ROS readers need of a recording."""

    path: Path
    kind: str  # e.g. "ROS 2 bag (mcap storage)"

    def topics(self) -> dict[str, TopicInfo]:
        """Every topic, by name."""
        ...

    def messages(self, topics: Collection[str]) -> Generator[RosMessage, None, None]:
        """The decoded messages of these topics in record-time order; TourFormatError
        naming topic and index for a message that does not decode."""
        ...


def decode_error(path: Path, topic: str, index: int, msgtype: str, error: Exception) -> Exception:
    """The one error for a message that cannot be decoded or used."""
    return TourFormatError(path, None, f"topic {topic} message {index} ({msgtype}): {error}")


def is_ros2_bag_folder(path: Path) -> bool:
    """A ROS 2 bag is a folder with a ``metadata.yaml``."""
    return path.is_dir() and (path / "metadata.yaml").is_file()


def is_recording(path: str | Path) -> bool:
    """Whether a path is one of the recordings this module opens (by suffix or folder)."""
    path = Path(path)
    return is_ros2_bag_folder(path) or path.suffix.lower() in SUFFIXES


def open_recording(path: str | Path) -> Recording:
    """A ROS 1 bag, a ROS 2 bag (its folder, or a storage file inside one), or an MCAP file."""
    from core.tours.log_readers.mcap_files import McapFile
    from core.tours.log_readers.ros_bags import RosBag

    path = Path(path)
    if not path.exists():
        raise TourFormatError(path, None, "no such file or folder")
    if is_ros2_bag_folder(path):
        return RosBag(path)
    if path.suffix.lower() in ROS2_STORAGE_SUFFIXES and is_ros2_bag_folder(path.parent):
        return RosBag(path.parent)
    if path.suffix.lower() == ROS1_SUFFIX:
        return RosBag(path)
    if path.suffix.lower() == ".mcap":
        return McapFile(path)
    raise TourFormatError(
        path,
        None,
        "not a ROS recording: expected a ROS 1 .bag, a ROS 2 bag folder (metadata.yaml) "
        "or an .mcap file",
    )

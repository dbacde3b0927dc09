"""Which topics of a ROS recording become the tour: chosen by flag, else by message type.

Scans (``sensor_msgs/LaserScan``) and odometry (``nav_msgs/Odometry``) are taken from the
only topic of their type when no flag names one; several candidates are an error that lists
them and the flag to choose with. Utterances come from the only ``std_msgs/String`` topic,
if there is exactly one, or from ``--utterance-topic``; truth only from ``--truth-topic``
(a PoseStamped topic may be anything, e.g. a navigation goal). tf is every
``tf2_msgs/TFMessage`` topic. ``suggest`` builds the flags a probe prints.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from core.errors import TourFormatError
from core.tours.log_readers.ros_messages import (
    LASER_SCAN,
    ODOMETRY,
    STRING,
    TF_MESSAGE,
    TRUTH_TYPES,
    normalized_type,
)
from core.tours.log_readers.ros_recordings import TopicInfo

TRUTH_NAMES = re.compile(r"truth|ground|groundtruth|gt\b|reference|mocap|vicon", re.IGNORECASE)
ROLES = {
    "scan": ("--scan-topic", (LASER_SCAN,)),
    "odometry": ("--odom-topic", (ODOMETRY,)),
    "utterance": ("--utterance-topic", (STRING,)),
    "truth": ("--truth-topic", TRUTH_TYPES),
}


@dataclass(frozen=True)
class TopicChoice:
    """The topics a tour is made of; None where the recording has none (or none chosen)."""

    scan: str
    odometry: str | None
    utterance: str | None
    truth: str | None
    tf: tuple[str, ...]

    def describe(self, topics: dict[str, TopicInfo]) -> str:
        """``scans /scan (sensor_msgs/msg/LaserScan), ...`` for provenance notes."""
        parts = [f"scans {self.scan}"]
        parts.append(f"odometry {self.odometry}" if self.odometry else "odometry from tf")
        parts += [f"utterances {self.utterance}"] if self.utterance else []
        parts += [f"true_pose {self.truth} ({topics[self.truth].msgtype})"] if self.truth else []
        parts += [f"tf {', '.join(self.tf)}"] if self.tf else []
        return "; ".join(parts)


def _of_type(topics: dict[str, TopicInfo], types: tuple[str, ...]) -> list[str]:
    return [t.name for t in topics.values() if t.msgtype in types and t.decodable and t.count != 0]


def _named(
    topics: dict[str, TopicInfo], role: str, name: str, path: Path, types: tuple[str, ...]
) -> str:
    flag = ROLES[role][0]
    if name not in topics:
        raise TourFormatError(
            path, None, f"{flag} {name}: no such topic; topics: {', '.join(topics) or 'none'}"
        )
    info = topics[name]
    if normalized_type(info.msgtype) not in types or not info.decodable:
        raise TourFormatError(
            path,
            None,
            f"{flag} {name}: its messages are {info.msgtype} ({info.encoding}); "
            f"{role} needs {' or '.join(types)} in ROS 1 or CDR encoding",
        )
    return name


def _pick(
    topics: dict[str, TopicInfo], role: str, flag_value: str | None, path: Path
) -> str | None:
    flag, types = ROLES[role]
    if flag_value is not None:
        return _named(topics, role, flag_value, path, types)
    if role == "truth":
        return None
    found = _of_type(topics, types)
    if len(found) > 1 and role != "utterance":
        raise TourFormatError(
            path, None, f"several {types[0]} topics ({', '.join(found)}): choose one with {flag}"
        )
    return found[0] if len(found) == 1 else None


def choose_topics(
    topics: dict[str, TopicInfo],
    path: Path,
    *,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    utterance_topic: str | None = None,
    truth_topic: str | None = None,
) -> TopicChoice:
    """The tour's topics; TourFormatError when there is no scan topic or a flag is wrong."""
    scan = _pick(topics, "scan", scan_topic, path)
    if scan is None:
        raise TourFormatError(
            path, None, f"no {LASER_SCAN} topic with messages; topics: {', '.join(topics)}"
        )
    return TopicChoice(
        scan=scan,
        odometry=_pick(topics, "odometry", odom_topic, path),
        utterance=_pick(topics, "utterance", utterance_topic, path),
        truth=_pick(topics, "truth", truth_topic, path),
        tf=tuple(_of_type(topics, (TF_MESSAGE,))),
    )


def suggest(topics: dict[str, TopicInfo]) -> list[str]:
    """The convert flags a probe suggests: one per role with a candidate topic."""
    flags = []
    for role, (flag, types) in ROLES.items():
        found = _of_type(topics, types)
        if role == "truth":
            found = [name for name in found if TRUTH_NAMES.search(name)]
        if role == "odometry":
            found = [name for name in found if not TRUTH_NAMES.search(name)] or found
        if found:
            flags.append(f"{flag} {found[0]}")
    return flags


@dataclass(frozen=True)
class Probe:
    """What ``tour probe`` reports of a recording: its kind, topics and suggested flags."""

    path: Path
    kind: str
    topics: tuple[TopicInfo, ...]
    flags: tuple[str, ...]


def probe(path: str | Path) -> Probe:
    """List a recording's topics (type, count, encoding) and the convert flags to use."""
    from core.tours.log_readers.ros_recordings import open_recording

    recording = open_recording(path)
    topics = recording.topics()
    return Probe(Path(path), recording.kind, tuple(topics.values()), tuple(suggest(topics)))

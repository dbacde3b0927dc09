"""A one-pass summary of a tour file: counts, extents and ground truth (``tour info``)."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from core.tours.format import (
    MESSAGE_TYPES,
    LaserGeometry,
    OdometryMessage,
    ScanMessage,
    TourHeader,
    TruePoseMessage,
    UtteranceMessage,
)
from core.tours.io import TourReader


@dataclass(frozen=True)
class TourSummary:
    """Counts and extents of one tour; distances in metres, times in seconds.

    ``own_geometry_scans`` counts scans carrying their own ``laser`` (laid out unlike the
    header's), ``own_geometries`` the distinct geometries among them.
    """

    path: str
    header: TourHeader
    counts: dict[str, int]
    duration_s: float
    distance_m: float
    true_distance_m: float
    utterances_with_meaning: int
    anticipatory_utterances: int
    file_bytes: int
    first_utterances: tuple[str, ...] = field(default=())
    own_geometry_scans: int = 0
    own_geometries: int = 0

    @property
    def has_ground_truth(self) -> bool:
        return bool(
            self.counts["true_pose"]
            or self.counts["true_relation"]
            or self.header.regions
            or self.utterances_with_meaning
        )

    def ground_truth_parts(self) -> list[str]:
        """Which kinds of ground truth the tour carries, in words."""
        parts = []
        if self.counts["true_pose"]:
            parts.append(f"{self.counts['true_pose']} true poses")
        if self.counts["true_relation"]:
            parts.append(f"{self.counts['true_relation']} relations")
        if self.header.regions:
            parts.append(f"{len(self.header.regions)} regions")
        if self.utterances_with_meaning:
            parts.append(f"{self.utterances_with_meaning} utterance meanings")
        return parts


class _PathLength:
    """Accumulates the length of a 2D polyline fed point by point."""

    def __init__(self) -> None:
        self.metres = 0.0
        self._last: tuple[float, float] | None = None

    def add(self, x: float, y: float) -> None:
        if self._last is not None:
            self.metres += math.hypot(x - self._last[0], y - self._last[1])
        self._last = (x, y)


def summarize_tour(path: str | Path) -> TourSummary:
    """Read a tour once, in constant memory, and summarize it.

    Distance travelled comes from the odometry messages, or from the scans' odometry
    poses when the log has no odometry messages (e.g. MIT CSAIL).
    """
    counts: Counter[str] = Counter({name: 0 for name in MESSAGE_TYPES})
    odometry, scan_odometry, truth = _PathLength(), _PathLength(), _PathLength()
    first_t: float | None = None
    last_t = 0.0
    with_meaning = anticipatory = 0
    samples: list[str] = []
    own_geometries: set[LaserGeometry] = set()
    own_scans = 0
    with TourReader(path) as reader:
        for message in reader:
            counts[message.type] += 1
            first_t = message.t if first_t is None else first_t
            last_t = message.t
            if isinstance(message, OdometryMessage):
                odometry.add(message.x, message.y)
            elif isinstance(message, ScanMessage):
                if message.odom is not None:
                    scan_odometry.add(message.odom.x, message.odom.y)
                if message.laser is not None:
                    own_scans += 1
                    own_geometries.add(message.laser)
            elif isinstance(message, TruePoseMessage):
                truth.add(message.x, message.y)
            elif isinstance(message, UtteranceMessage):
                with_meaning += message.meaning is not None
                anticipatory += bool(message.meaning and message.meaning.anticipatory)
                if len(samples) < 3:
                    samples.append(message.text)
        header = reader.header
    distance = odometry.metres if counts["odometry"] else scan_odometry.metres
    return TourSummary(
        path=str(path),
        header=header,
        counts=dict(counts),
        duration_s=0.0 if first_t is None else last_t - first_t,
        distance_m=distance,
        true_distance_m=truth.metres,
        utterances_with_meaning=with_meaning,
        anticipatory_utterances=anticipatory,
        file_bytes=Path(path).stat().st_size,
        first_utterances=tuple(samples),
        own_geometry_scans=own_scans,
        own_geometries=len(own_geometries),
    )

"""What the log readers hand on: time-ordered records and the counts of what they read.

A record is one tour message plus, for scans, the scan's index in the original log (its
ordinal among the log's laser lines or scan objects, counted from 0 before any decimation),
which is what narrations and relations are keyed to.

Every reader writes a missing return the same way (``no_returns_as_null``): a range that is
not finite (NaN, inf, or flagged invalid by the sensor), below the laser's ``range_min`` or
at or beyond its ``range_max`` becomes ``None``, counted by cause in ``ReadStats.null_ranges``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from core.tours.format import LaserGeometry, Message

MAX_REASONS_KEPT = 5


@dataclass(frozen=True)
class LogRecord:
    """One message; ``scan_index`` is set for scans only."""

    message: Message
    scan_index: int | None = None

    def retimed(self, t_s: float) -> LogRecord:
        """The same record at another time (used when a late message is clamped)."""
        if t_s == self.message.t:
            return self
        return LogRecord(self.message.model_copy(update={"t": t_s}), self.scan_index)


@dataclass
class ReadStats:
    """Counts a reader fills in while it streams: the report of one pass over a log."""

    messages: Counter[str] = field(default_factory=Counter)
    skipped: Counter[str] = field(default_factory=Counter)
    malformed: int = 0
    malformed_reasons: list[str] = field(default_factory=list)
    clamped: int = 0
    max_clamp_s: float = 0.0
    held_scans: int = 0  # scans whose time stepped back behind the previous scan's
    null_ranges: Counter[str] = field(default_factory=Counter)
    own_geometry_scans: int = 0
    time_source: str = "log"
    synthesized_times: int = 0

    def count_malformed(self, reason: str) -> None:
        """Count one malformed line or object, keeping the first few reasons."""
        self.malformed += 1
        if len(self.malformed_reasons) < MAX_REASONS_KEPT:
            self.malformed_reasons.append(reason)


def no_returns_as_null(
    ranges_m: np.ndarray | list[float],
    laser: LaserGeometry,
    stats: ReadStats,
    decimals: int | None = None,
) -> list[float | None]:
    """Ranges in metres as a scan's ``ranges``: missing returns None (counted by cause).

    ``ranges_m`` has shape (beam_count,), NaN where the sensor flagged a reading invalid;
    ``decimals`` rounds the kept ranges (float32 sources).
    """
    ranges = np.asarray(ranges_m, dtype=float)
    invalid = ~np.isfinite(ranges)
    below = ~invalid & (ranges < laser.range_min)
    beyond = ~invalid & (ranges >= laser.range_max)
    causes = {"invalid": invalid, "below range_min": below, "at or beyond range_max": beyond}
    stats.null_ranges.update({cause: int(n) for cause, mask in causes.items() if (n := mask.sum())})
    kept = ranges if decimals is None else ranges.round(decimals)
    missing = invalid | below | beyond
    return [None if gone else r for gone, r in zip(missing.tolist(), kept.tolist(), strict=True)]


class LogSource(Protocol):
    """What every reader offers: laser geometry at once, records on iteration, and the
    tour times of the scans a relations file names."""

    laser: LaserGeometry
    stats: ReadStats
    source: str
    notes: str

    def records(self) -> Iterator[LogRecord]:
        """Time-ordered records; fills ``stats`` as it goes."""
        ...

    def scan_times(self, wanted: set[float]) -> tuple[dict[float, float], set[float]]:
        """Tour times of the scans named by ``wanted`` log times (for Freiburg relations):
        (log time -> tour time) and the wanted times that already are tour times."""
        ...


class MessageStream(Iterator[Message]):
    """The messages of a reader, one pass; ``stats`` is complete once it is exhausted."""

    def __init__(self, reader: LogSource) -> None:
        self.reader = reader
        self._records = reader.records()

    @property
    def stats(self) -> ReadStats:
        """The reader's counts so far (complete once the stream is exhausted)."""
        return self.reader.stats

    def __iter__(self) -> MessageStream:
        return self

    def __next__(self) -> Message:
        return next(self._records).message


def tour_scan_times(
    records: Iterator[LogRecord], wanted: set[float]
) -> tuple[dict[float, float], set[float]]:
    """``scan_times`` of a log without ipc times: ({}, the wanted times that are scan times)."""
    found = {
        record.message.t
        for record in records
        if record.scan_index is not None and record.message.t in wanted
    }
    return {}, found

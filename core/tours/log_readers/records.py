"""What the log readers hand on: time-ordered records and the counts of what they read.

A record is one tour message plus, for scans, the scan's index in the original log (its
ordinal among the log's laser lines or scan objects, counted from 0 before any decimation),
which is what narrations and relations are keyed to.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Protocol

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

    def count_malformed(self, reason: str) -> None:
        """Count one malformed line or object, keeping the first few reasons."""
        self.malformed += 1
        if len(self.malformed_reasons) < MAX_REASONS_KEPT:
            self.malformed_reasons.append(reason)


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

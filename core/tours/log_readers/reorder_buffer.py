"""A bounded reorder buffer: turns a nearly time-ordered stream into a time-ordered one.

Real logs are written by several processes, so their timestamps can step backwards a little
(intel.clf: 631 FLASER steps back, by up to 0.90 s). The buffer holds every item whose time
is within ``window_s`` of the newest time seen, and releases an item once the newest time is
more than ``window_s`` past it. Memory is bounded by the number of items per window, not by
the log length.

An item that arrives later than the window allows (its time is before the last released
time) cannot be put in its place any more: it is *clamped* to the last released time and
counted in ``clamped``. Items with equal times keep their input order.

Some logs' clocks cannot be reordered into anything useful: timestamps printed with ``%g``
(csail-corrected.log: every line reads 1.13486e+09), clocks running backwards, or garbage
(infinite-corridor-corrected.log: 1,937 of its 1,941 FLASER lines read 4.29497e+09).
``check_scan_times`` judges a log by its scans' times in file order, by majority: the times
are kept when they advance on most steps between consecutive scans *and* most scans arrive
within the window (are not clamped). Otherwise the reader synthesizes time from file order
(``synthesized_time``): scan k, and every message between scans k-1 and k, at k / rate.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

from core.tours.log_readers.records import LogRecord, ReadStats

T = TypeVar("T")

DEFAULT_WINDOW_S = 2.0


class ReorderBuffer(Generic[T]):
    """Sorts ``(t_s, item)`` pairs by time within a window of ``window_s`` seconds."""

    def __init__(self, window_s: float = DEFAULT_WINDOW_S) -> None:
        if window_s < 0.0:
            raise ValueError("window_s must be >= 0")
        self.window_s = window_s
        self.clamped = 0
        self.max_clamp_s = 0.0
        self._heap: list[tuple[float, int, T]] = []
        self._sequence = 0
        self._newest_s = float("-inf")
        self._released_s = float("-inf")

    def push(self, t_s: float, item: T) -> list[tuple[float, T]]:
        """Add one item; returns the items now safe to release, in time order."""
        if t_s < self._released_s:
            self.clamped += 1
            self.max_clamp_s = max(self.max_clamp_s, self._released_s - t_s)
            t_s = self._released_s
        heapq.heappush(self._heap, (t_s, self._sequence, item))
        self._sequence += 1
        self._newest_s = max(self._newest_s, t_s)
        return self._release(self._newest_s - self.window_s)

    def flush(self) -> list[tuple[float, T]]:
        """Release everything still held, in time order."""
        return self._release(float("inf"))

    def _release(self, until_s: float) -> list[tuple[float, T]]:
        released = []
        while self._heap and self._heap[0][0] <= until_s:
            t_s, _, item = heapq.heappop(self._heap)
            self._released_s = t_s
            released.append((t_s, item))
        return released

    def ordered(self, pairs: Iterable[tuple[float, T]]) -> Iterator[tuple[float, T]]:
        """The whole stream in time order (times of clamped items replaced)."""
        for t_s, item in pairs:
            yield from self.push(t_s, item)
        yield from self.flush()


HOLD_STEP_S = 1e-6  # a held scan's time after the previous scan's: a microsecond, CARMEN's print


class ScanClock:
    """Scan times in file order made to advance: a scan whose time steps back behind the
    previous scan's is held a microsecond after it (counted in ``held``), so one laser's
    scans keep the order it wrote them in, however their timestamps jitter, and a held scan
    has a time of its own (a true pose or relation at it names it alone)."""

    def __init__(self) -> None:
        self.held = 0
        self._last_s = float("-inf")

    def time(self, t_s: float) -> float:
        """The time of the next scan, whose own timestamp is ``t_s``."""
        if t_s < self._last_s:
            self.held += 1
            t_s = self._last_s + HOLD_STEP_S
        self._last_s = t_s
        return t_s


def ordered_records(
    unordered: Iterable[tuple[float, LogRecord]], window_s: float, stats: ReadStats
) -> Iterator[LogRecord]:
    """A reader's (time, record) pairs in time order, counted into ``stats``."""
    buffer: ReorderBuffer[LogRecord] = ReorderBuffer(window_s)
    for t_s, record in buffer.ordered(unordered):
        stats.messages[record.message.type] += 1
        yield record.retimed(t_s)
    stats.clamped, stats.max_clamp_s = buffer.clamped, buffer.max_clamp_s


@dataclass(frozen=True)
class TimeCheck:
    """The verdict on a log's scan times: usable, and why (counts of the steps judged)."""

    usable: bool
    reason: str


def check_scan_times(times_s: Sequence[float], window_s: float = DEFAULT_WINDOW_S) -> TimeCheck:
    """Whether scan times, in file order, are kept (see the module docstring for the rule)."""
    steps = len(times_s) - 1
    if steps < 1:
        return TimeCheck(True, "fewer than two scans")
    advancing = sum(b > a for a, b in zip(times_s, times_s[1:]))
    late, newest = 0, float("-inf")
    for t_s in times_s:
        late += t_s < newest - window_s
        newest = max(newest, t_s)
    counts = f"{advancing} of {steps} steps advance, {late} of {len(times_s)} scans late"
    usable = 2 * advancing > steps and 2 * late <= len(times_s)
    return TimeCheck(usable, counts)


def synthesized_time(scans_before: int, rate_hz: float) -> float:
    """Synthetic time of a message with ``scans_before`` scans before it in the file (s)."""
    return scans_before / rate_hz

"""Freiburg slamevaluation ``.relations`` files, re-expressed in tour time.

Each line is ``t1 t2 dx dy dz droll dpitch dyaw`` (8 numbers): the relative pose from the
robot at time t1 to the robot at time t2, metres and radians; z, roll and pitch are dropped
(they are 0 in planar logs). In the Radish CARMEN logs t1 and t2 are the *ipc* timestamps
of laser lines (aces: every one equals a FLASER ipc timestamp, none a logger timestamp),
whereas the tour's time is the logger timestamp. So a relation is matched through a map
ipc time -> logger time (``CarmenLog.scan_times``); a time that is not an ipc time but is
itself a scan's tour time is kept as is; a relation with a time matching neither is
unmatched: counted and dropped.

The relations file is small, so it is read whole; messages are sorted by
``t = max(t1, t2)`` and merged into the time-ordered stream after the scans they follow.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from pathlib import Path

from core.errors import TourFormatError
from core.tours.format import TrueRelationMessage
from core.tours.log_readers.carmen_lines import MalformedLine, number
from core.tours.log_readers.records import LogRecord
from core.tours.log_readers.source_files import open_text

RELATION_TOKENS = 8


@dataclass(frozen=True)
class Relation:
    """One line of a relations file, in the file's own time base (seconds)."""

    line_number: int
    t1: float
    t2: float
    dx: float
    dy: float
    dtheta: float


def parse_relation(tokens: list[str]) -> tuple[float, float, float, float, float]:
    """(t1, t2, dx, dy, dyaw) of one line's tokens; MalformedLine if it is not 8 numbers."""
    if len(tokens) != RELATION_TOKENS:
        raise MalformedLine(
            f"relation: {len(tokens)} tokens, expected {RELATION_TOKENS} "
            "(t1 t2 dx dy dz droll dpitch dyaw)"
        )
    values = [number(token, f"relation field {k + 1}") for k, token in enumerate(tokens)]
    return values[0], values[1], values[2], values[3], values[7]


def read_relations(path: str | Path) -> list[Relation]:
    """Every relation in the file, in file order; TourFormatError names a bad line."""
    relations = []
    with open_text(path) as lines:
        for line_number, line in enumerate(lines, start=1):
            tokens = line.split()
            if not tokens or tokens[0].startswith("#"):
                continue
            try:
                relations.append(Relation(line_number, *parse_relation(tokens)))
            except MalformedLine as error:
                raise TourFormatError(path, line_number, str(error)) from None
    return relations


def relation_times(relations: Iterable[Relation]) -> set[float]:
    """Every time a relation names (the keys to look up in a log's time map)."""
    return {t for relation in relations for t in (relation.t1, relation.t2)}


def to_tour_time(
    relations: Iterable[Relation],
    ipc_to_tour: Mapping[float, float],
    tour_scan_times: AbstractSet[float] = frozenset(),
) -> tuple[list[TrueRelationMessage], int]:
    """Relations as messages in tour time, sorted by ``t``; and how many were unmatched."""

    def tour_time(t: float) -> float | None:
        if t in ipc_to_tour:
            return ipc_to_tour[t]
        return t if t in tour_scan_times else None

    messages, unmatched = [], 0
    for relation in relations:
        t1, t2 = tour_time(relation.t1), tour_time(relation.t2)
        if t1 is None or t2 is None:
            unmatched += 1
            continue
        messages.append(
            TrueRelationMessage(
                t=max(t1, t2), t1=t1, t2=t2, dx=relation.dx, dy=relation.dy, dtheta=relation.dtheta
            )
        )
    messages.sort(key=lambda message: message.t)
    return messages, unmatched


def merge_relations(
    records: Iterable[LogRecord], relations: list[TrueRelationMessage]
) -> Iterator[LogRecord]:
    """The records with the (time-sorted) relations merged in; a relation at time t comes
    after every record with time <= t."""
    pending = iter(relations)
    upcoming = next(pending, None)
    for record in records:
        while upcoming is not None and upcoming.t < record.message.t:
            yield LogRecord(upcoming)
            upcoming = next(pending, None)
        yield record
    while upcoming is not None:
        yield LogRecord(upcoming)
        upcoming = next(pending, None)

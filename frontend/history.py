"""The guide panel's utterance history, folded from the session's typed events.

One row per utterance with its newest status: the session reports an utterance when it is
received, then what became of it when its node is finished (labelled, queued, grounded,
not understood), each as its own ``UtteranceEvent``; the outcome replaces the pending row.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

from app.session.protocol import Event, SessionStateEvent, UtteranceEvent

PENDING = ("received", "queued")  # statuses a later event of the same words replaces


@dataclass(frozen=True)
class HistoryRow:
    """One utterance as the guide reads it: its words, the node it was heard at, its fate."""

    text: str
    status: str
    node: int | None = None
    detail: str = ""


@dataclass
class UtteranceHistory:
    """The rows of one session, oldest first; ``seen`` holds the event ``seq`` folded in."""

    rows: list[HistoryRow] = field(default_factory=list)
    seen: set[int] = field(default_factory=set)
    received: Counter[str] = field(default_factory=Counter)  # never reset: echoes count it
    floor: int = -1  # seq of the last reset: events before it belong to the old run

    def add(self, events: Iterable[Event]) -> None:
        """Fold events in; a publisher may resend old ones (deduplicated by ``seq``).

        A ``session_state`` event with ``reset`` (a seek re-ran the tour) clears the rows;
        events other than utterances are ignored.
        """
        for event in events:
            if (
                isinstance(event, SessionStateEvent)
                and event.reset
                and (event.seq or 0) > self.floor
            ):
                self.rows.clear()
                self.seen.clear()
                self.floor = event.seq or 0  # older events (late from another path) are stale
            if (event.seq if event.seq is not None else self.floor) < self.floor:
                continue
            if isinstance(event, UtteranceEvent) and event.seq not in self.seen:
                self.seen.add(event.seq)
                if event.status == "received":
                    self.received[event.text] += 1
                self._fold(event)

    def _fold(self, event: UtteranceEvent) -> None:
        row = HistoryRow(event.text, event.status, event.node, event.detail)
        pending = self._pending(event.text, event.status == "undone")
        if pending is None or event.status == "received":  # the same words said again
            self.rows.append(row)
            return
        heard_at = self.rows[pending].node  # where it was heard, not where it was grounded
        self.rows[pending] = replace(row, node=heard_at if heard_at is not None else row.node)

    def _pending(self, text: str, undone: bool = False) -> int | None:
        """Index of the newest row of ``text`` still waiting for its outcome (``undone``:
        the newest row of ``text`` whatever its outcome, which the undo replaces)."""
        for k in range(len(self.rows) - 1, -1, -1):
            row = self.rows[k]
            if row.text == text and (row.status in PENDING or (undone and row.status != "undone")):
                return k
        return None


REFUSED_KEPT = 5


@dataclass
class Echo:
    """One browser's own words before the session reports them, and those it refused.

    Send shows a "received" row at once (the session queued the words); it goes when the
    session's own "received" event for the same words arrives, whose row then turns into
    the outcome. A refusal (too long, tour finished, no right to speak) stays as a row.
    Local rows keep the order they were made in, after the session's rows.
    """

    # (row, received count when sent: None for a refusal)
    local: list[tuple[HistoryRow, int | None]] = field(default_factory=list)

    def sent(self, text: str, history: UtteranceHistory) -> None:
        """``text`` was queued by the session."""
        self.local.append((HistoryRow(text, "received"), history.received[text]))

    def refuse(self, text: str, reason: str) -> None:
        """``text`` was not taken, for ``reason``; the oldest refusals beyond
        ``REFUSED_KEPT`` go."""
        self.local.append((HistoryRow(text, "refused", None, reason), None))
        refusals = [k for k, (_, count) in enumerate(self.local) if count is None]
        for k in reversed(refusals[:-REFUSED_KEPT]):
            del self.local[k]

    def rows(self, history: UtteranceHistory) -> tuple[HistoryRow, ...]:
        """The session's rows, then this browser's refused and still pending ones."""
        self.local = [
            (row, count)
            for row, count in self.local
            if count is None or history.received[row.text] <= count
        ]
        return (*history.rows, *(row for row, _ in self.local))

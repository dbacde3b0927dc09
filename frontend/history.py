"""The guide panel's utterance history, folded from the session's typed events.

One row per utterance with its newest status: the session reports an utterance when it is
received, then what became of it when its node is finished (labelled, queued, grounded,
not understood), each as its own ``UtteranceEvent``; the outcome replaces the pending row.
"""

from __future__ import annotations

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

    def add(self, events: Iterable[Event]) -> None:
        """Fold events in; a publisher may resend old ones (deduplicated by ``seq``).

        A ``session_state`` event with ``reset`` (a seek re-ran the tour) clears the rows;
        events other than utterances are ignored.
        """
        for event in events:
            if isinstance(event, SessionStateEvent) and event.reset:
                self.rows.clear()
                self.seen.clear()
            if isinstance(event, UtteranceEvent) and event.seq not in self.seen:
                self.seen.add(event.seq)
                self._fold(event)

    def _fold(self, event: UtteranceEvent) -> None:
        row = HistoryRow(event.text, event.status, event.node, event.detail)
        pending = self._pending(event.text)
        if pending is None or event.status == "received":  # the same words said again
            self.rows.append(row)
            return
        heard_at = self.rows[pending].node  # where it was heard, not where it was grounded
        self.rows[pending] = replace(row, node=heard_at if heard_at is not None else row.node)

    def _pending(self, text: str) -> int | None:
        """Index of the newest row of ``text`` still waiting for its outcome."""
        for k in range(len(self.rows) - 1, -1, -1):
            if self.rows[k].text == text and self.rows[k].status in PENDING:
                return k
        return None

"""Undo of the guide's last utterance, on the worker thread (the ``undo`` control).

The driver remembers every utterance its input applied (``Said``: typed, spoken or streamed,
not a tour file's own), newest last. ``undo_last`` takes the newest one not yet undone out
of every engine (``Engine.retract_utterance``: its labels, what they propagated, its queued
or grounded descriptions), out of a replay's typed utterances (a later seek back does not
bring it again) and, if a seek back put it ahead of the replay again, out of the messages
still to come. Its events say what was undone: an ``utterance`` event with status
``undone`` (where, which labels, how many particles' descriptions) and the nodes whose
likeliest label changed. The control is journaled like every other, so a restored session
undoes the same utterance at the same point.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from app.session.errors import SessionConflict
from app.session.protocol import UtteranceEvent, _Event
from core.mapping.retraction import Retraction
from core.tours.format import Message, UtteranceMessage

if TYPE_CHECKING:
    from app.session.driver import ReplayDriver


class Said:
    """The utterances a session's input applied, oldest first (worker thread only)."""

    def __init__(self) -> None:
        self._utterances: list[UtteranceMessage] = []

    def add(self, utterance: UtteranceMessage) -> None:
        self._utterances.append(utterance)

    def pop(self) -> UtteranceMessage:
        """The newest utterance not yet undone; SessionConflict when there is none."""
        if not self._utterances:
            raise SessionConflict("nothing to undo: the guide has said nothing (else) yet")
        return self._utterances.pop()

    def __len__(self) -> int:
        return len(self._utterances)


def undo_last(driver: ReplayDriver) -> list[_Event]:
    """Take the guide's newest utterance out of the session; the events that say so."""
    engine = driver.engine
    if engine is None:
        raise SessionConflict(f"session {driver.id} has no engine yet")
    utterance = driver.said.pop()
    retraction = engine.retract_utterance(utterance)
    if driver.baseline is not None:
        driver.baseline.retract_utterance(utterance)
    driver.injected = [u for u in driver.injected if u is not utterance]
    if retraction is None:  # a seek went back before it: it is still to come in the replay
        _drop_upcoming(driver, utterance)
    node = None if retraction is None else retraction.node
    event = driver.publisher.hub.make(
        UtteranceEvent,
        node=node,
        t=utterance.t,
        text=utterance.text,
        status="undone",
        detail=_detail(retraction),
        source=utterance.source,
    )
    changed = [] if node is None else driver.watcher.labels_changed(engine, node)
    return [event, *changed]


def _detail(retraction: Retraction | None) -> str:
    if retraction is None or retraction.node is None:
        return "taken back before it was heard"
    parts = [f"heard at node {retraction.node}"]
    if retraction.labels:
        parts.append("labels taken back: " + ", ".join(retraction.labels))
    if retraction.queued:
        parts.append(f"dequeued in {retraction.queued} particles")
    if retraction.grounded:
        parts.append(f"grounding taken back in {retraction.grounded} particles")
    return "; ".join(parts)


def _drop_upcoming(driver: ReplayDriver, utterance: UtteranceMessage) -> None:
    """Leave ``utterance`` out of the replay's messages still to come (the driver's merged
    stream of the tour file and its typed utterances, and the message it holds next)."""
    if driver._pending is utterance:
        driver._pending = next(driver._stream, None)
    driver._stream = _without(driver._stream, utterance)


def _without(stream: Iterator[Message], utterance: UtteranceMessage) -> Iterator[Message]:
    return (message for message in stream if message is not utterance)

"""The worker side of a session: engines, replay control, ground truth, publishing.

Everything here runs on the session's worker thread only; the driver reaches the rest of
the world through its ``Publisher`` alone. Pacing is ``app.session.pacing``. A seek behind
the current position rebuilds the engines and re-runs the tour from its start without
events, then sends one ``session_state`` with ``reset``. ``truth`` collects the ground truth
of every message fed since the last rebuild, for the scene's true path and the exports.
Every input, control and change of state is journaled before it is applied, with the message
index reached; ``app.session.restore`` re-feeds the journal after a restart.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Generator, Iterator
from typing import Any

from app.session.journal import NULL_JOURNAL, Journal
from app.session.pacing import Pacer
from app.session.protocol import (
    Control,
    FinishControl,
    PauseControl,
    PlayControl,
    SeekControl,
    SessionInfo,
    SessionState,
    SpeedControl,
    StepControl,
    UndoControl,
    UtteranceEvent,
    _Event,
    heard,
    speed_factor,
)
from app.session.publisher import Publisher, snapshot_of
from app.session.scene import scene_update
from app.session.tour_sources import TourSource
from app.session.undo import Said, undo_last
from app.session.watcher import EngineWatcher
from core.config import EngineConfig
from core.errors import SemanticMapsError
from core.evaluation.ground_truth import TruthRecorder
from core.mapping.engine import Engine
from core.tours.format import Message, UtteranceMessage


class ReplayDriver:
    """Feeds a session's engines and answers its commands (worker thread only)."""

    def __init__(
        self,
        publisher: Publisher,
        source: TourSource,
        config: EngineConfig,
        baseline: bool,
        speed: float | str,
        play: bool,
        snapshot_interval_s: float = 1.0,
        journal: Journal = NULL_JOURNAL,
    ) -> None:
        self.publisher, self.source, self.config, self.journal = publisher, source, config, journal
        self.id = publisher.session_id
        self.snapshot_interval_s, self.with_baseline = snapshot_interval_s, baseline
        self.state: SessionState = (
            "live" if source.kind == "live" else ("playing" if play else "paused")
        )
        self.pacer = Pacer(speed_factor(speed))
        self.watcher = EngineWatcher(publisher.hub)
        self.truth = TruthRecorder()
        self.injected: list[UtteranceMessage] = []
        self.said = Said()  # the input's utterances, for undo
        self.engine: Engine | None = None
        self.baseline: Engine | None = None
        self.index = 0
        self.t: float | None = None
        self.error: str | None = None
        self._file_stream: Generator[Message, None, None] | None = None
        self._stream: Iterator[Message] = iter(())
        self._pending: Message | None = None
        self._dirty, self._last_publish, self.quiet = False, -math.inf, False
        self._events: list[_Event] = []
        publisher.publish(self.info())  # readers see the session before its worker starts

    def info(self) -> SessionInfo:
        """Where the session is now (the body of REST session responses)."""
        return SessionInfo(
            id=self.id,
            kind=self.source.kind,
            tour=self.source.name,
            mode=self.config.mode,
            state=self.state,
            speed="max" if math.isinf(self.pacer.speed) else self.pacer.speed,
            particles=self.config.particles,
            nodes=len(self.engine.nodes) if self.engine else 0,
            baseline_nodes=len(self.baseline.nodes) if self.baseline else None,
            t=self.t,
            message_index=self.index,
            messages_total=self.source.messages_total,
            t_span=list(self.source.t_span) if self.source.t_span else None,
            error=self.error,
        )

    def build(self) -> None:
        """Fresh engines and truth at the start of the tour (typed utterances merged back in)."""
        self.close()
        self.engine = Engine(self.source.header, self.config)
        self.baseline = (
            Engine(self.source.header, self.config.for_baseline()) if self.with_baseline else None
        )
        self.watcher.reset()
        self.truth = TruthRecorder()
        self._file_stream = self.source.messages()
        self._stream = heapq.merge(self._file_stream, list(self.injected), key=lambda m: m.t)
        self._pending = next(self._stream, None)
        self.index, self.t, self._dirty = 0, None, True
        self.pacer.reanchor()
        self.publish(force=True)

    def close(self) -> None:
        """Close the tour file, if one is open."""
        if self._file_stream is not None:
            self._file_stream.close()

    def wait_s(self) -> float | None:
        """Seconds until the next message is due while playing; None: idle (wait for input)."""
        if self.state != "playing" or self.engine is None:
            return None
        if self._pending is None:
            return 0
        return self.pacer.wait_s(self._pending.t)

    def advance(self) -> None:
        """Feed the next message of the tour, or finish the tour when there is none."""
        if self._pending is None:
            return self._finish()
        message, self._pending = self._pending, next(self._stream, None)
        self._feed(message)

    def _built(self) -> Engine:
        if self.engine is None:
            raise SemanticMapsError(f"session {self.id} has no engine yet")
        return self.engine

    def _feed(self, message: Message) -> None:
        engine = self._built()
        finished = engine.feed(message)
        if self.baseline is not None:
            self.baseline.feed(message)
        self.truth.feed(message)  # every message, live input too: the exports' ground truth
        self.index, self.t = self.index + 1, message.t
        self._emit(self.watcher.after_feed(engine, finished))
        if finished:
            self._dirty = True
            if self.state == "playing":  # where the replay is, for a restart
                self.journal.append("state", index=self.index, state=self.state)
            self.publish()

    def catch_up(self, index: int) -> None:
        """Feed the tour's messages until ``index`` messages are in (a restore)."""
        while self.index < index and self._pending is not None:
            self.advance()

    def _finish(self) -> None:
        engine = self._built()
        before = len(engine.nodes)
        engine.finish()
        if self.baseline is not None:
            self.baseline.finish()
        self._emit(self.watcher.after_feed(engine, engine.nodes[before:]))
        self._dirty = True
        self._set_state("finished")

    # --- commands ---
    def handle(self, action: str, value: Any, input_seq: int | None = None) -> Any:
        """Run ``query`` (value: fn(driver)), ``feed`` (a message) or a control (journaled)."""
        if self.state == "failed" and action != "query":
            raise SemanticMapsError(f"session {self.id} failed: {self.error}")
        if action == "query":
            return value(self)
        if self.state == "finished" and action == "feed":
            raise SemanticMapsError(f"session {self.id} is finished: input is refused")
        if action == "feed":
            message = heard(value, self.t, replay=self.source.kind != "live")
            record = {"message": message.model_dump(mode="json"), "input_seq": input_seq}
            self.journal.append("feed", index=self.index, **record)
            return self._input(message)
        record = {"control": value.model_dump(), "input_seq": input_seq}
        self.journal.append("control", True, index=self.index, **record)
        return self._control(value)

    def _input(self, message: Message) -> SessionInfo:
        if isinstance(message, UtteranceMessage):
            if self.source.kind != "live":  # typed during a replay: heard now
                self.injected.append(message)
            self.said.add(message)
            received = self.publisher.hub.make(
                UtteranceEvent,
                node=None,
                t=message.t,
                text=message.text,
                status="received",
                source=message.source,
                confidence=message.confidence,
                chosen=message.chosen,
            )
            self._emit([received])
        self._feed(message)
        self.publisher.publish(self.info())  # readers see the message count at once
        return self.publisher.published.info

    def _control(self, control: Control) -> SessionInfo:
        self.pacer.reanchor()
        if isinstance(control, PlayControl):
            self._set_state(
                "playing" if self._pending is not None or self.state != "finished" else "finished"
            )
        elif isinstance(control, PauseControl):
            self._set_state("paused" if self.state == "playing" else self.state)
        elif isinstance(control, SpeedControl):
            self.pacer.speed = speed_factor(control.factor)
            self._set_state(self.state)
        elif isinstance(control, StepControl):
            self._step(control.nodes)
        elif isinstance(control, SeekControl):
            self._seek(control)
        elif isinstance(control, FinishControl) and self.state != "finished":
            self._finish()
        elif isinstance(control, UndoControl):
            self._emit(undo_last(self))
            self._dirty = True
            self.publish(force=True)
        return self.publisher.published.info

    def _step(self, nodes: int) -> None:
        target = len(self._built().nodes) + nodes
        while len(self._built().nodes) < target and self.state != "finished":
            self.advance()
        self._set_state("paused" if self.state != "finished" else "finished")

    def _seek(self, seek: SeekControl) -> None:
        resume: SessionState = "playing" if self.state == "playing" else "paused"
        self.quiet = True
        try:
            if seek.behind(len(self._built().nodes), self.t):
                self.build()
            while self._pending is not None and not seek.reached(
                len(self._built().nodes), self._pending.t
            ):
                self.advance()
        finally:
            self.quiet = False
        self._dirty = True
        end: SessionState = "finished" if self.state == "finished" else "paused"
        self._set_state(resume if self._pending is not None else end, reset=True)

    def fail(self, error: BaseException) -> None:
        """The engine failed: report it, keep the last good snapshots, refuse commands."""
        self.error = f"{type(error).__name__}: {error}"
        self._dirty = False  # keep the last good snapshots: the engine may be inconsistent
        self._emit([self.publisher.error_event(f"the session failed: {self.error}")])
        self._set_state("failed")

    # --- publishing ---
    def _emit(self, events: list[_Event]) -> None:
        if events and not self.quiet:
            self._events += self.publisher.emit(events)

    def _set_state(self, state: SessionState, reset: bool = False) -> None:
        if state != self.state or state == "finished":
            self.journal.append("state", state == "finished", index=self.index, state=state)
        self.state = state
        self.publish(force=True)
        self.publisher.state_event(reset)

    def publish_if_dirty(self) -> None:
        """Publish the snapshots if the engines changed since the last publish."""
        if self._dirty:
            self.publish(force=True)

    def publish(self, force: bool = False) -> None:
        """Snapshots for readers and sinks: at most every snapshot_interval_s while playing."""
        now = time.monotonic()
        if self.quiet or (not force and now - self._last_publish < self.snapshot_interval_s):
            self.publisher.publish(self.info())
            return
        old = self.publisher.published
        snapshot = snapshot_of(self.engine) if self.engine and self._dirty else old.snapshot
        baseline = snapshot_of(self.baseline) if self.baseline and self._dirty else old.baseline
        self._last_publish, self._dirty = now, False
        events, self._events = self._events, []
        info = self.info()
        update = scene_update(
            info, snapshot, baseline, events, self.engine, self.baseline is not None, self.truth
        )
        self.publisher.publish(info, update)

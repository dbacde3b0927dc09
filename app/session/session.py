"""Sessions: one tour being mapped, driven by one worker thread through a bounded queue.

A session's ``ReplayDriver`` owns an ``Engine`` (and a baseline engine fed the same
messages). Only the worker thread touches them: web handlers and viewer callbacks enqueue
commands (a message, an utterance, play, pause, step, seek, speed, a query) and read what
the worker published through the session's ``Publisher``: an immutable ``Published``
(snapshots + ``SessionInfo``), swapped in one assignment, and events on its ``EventHub``.
Scene sinks (the viser frontend) get every published snapshot with the events since the
previous one, on the worker thread. ``SessionManager`` (``app.session.manager``) makes them.

Input is checked before it is queued (``app.session.limits``: bounds, the session's clock);
what the worker refuses later comes back through the command's future and an ``error``
event on the hub. A session restored from its journal re-feeds it first, on the worker.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any

from app.session.driver import ReplayDriver
from app.session.errors import SessionBusy, SessionConflict
from app.session.events import CLOSED
from app.session.journal import NULL_JOURNAL, Journal
from app.session.limits import check_message, check_time
from app.session.protocol import (
    Control,
    ErrorEvent,
    Input,
    SessionInfo,
    UndoControl,
    UtteranceInput,
)
from app.session.publisher import Published, Publisher
from app.session.restore import refeed
from app.session.scene import SceneSink
from app.session.tour_sources import TourSource
from app.settings import Settings
from core.config import EngineConfig
from core.errors import SemanticMapsError
from core.tours.format import ScanMessage, UtteranceMessage

log = logging.getLogger(__name__)
DUPLICATE = "duplicate"  # what a re-sent input's future gives: it was taken the first time


@dataclass(frozen=True)
class Command:
    """One request for the worker; its future gets the result or the error."""

    action: str  # feed | control | query | stop
    value: Any = None
    future: Future = field(default_factory=Future)
    input_seq: int | None = None  # the sender's sequence number, if it numbers its input


class Session:
    """One tour being mapped (replayed from a file, or live from a websocket)."""

    def __init__(
        self,
        session_id: str,
        source: TourSource,
        config: EngineConfig,
        settings: Settings,
        sinks: Callable[[], Sequence[SceneSink]],
        speed: float | str = 1.0,
        play: bool = False,
        baseline: bool = True,
        journal: Journal = NULL_JOURNAL,
        backlog: Sequence[dict] = (),
    ) -> None:
        self.id, self.source, self.config = session_id, source, config
        self.live, self.horizon_s = source.kind == "live", settings.max_time_jump_s
        self.publisher = Publisher(session_id, sinks)
        self.hub = self.publisher.hub
        self._commands: queue.Queue[Command] = queue.Queue(settings.queue_size)
        self._input_lock, self._last_input_t = threading.Lock(), -math.inf
        self._finished, self.last_active = False, time.monotonic()
        self.last_seq = -1  # the highest input sequence number taken
        self._closing, self._drain = threading.Event(), False
        self.journal, self._backlog = journal, list(backlog)
        self.driver = ReplayDriver(
            self.publisher,
            source,
            config,
            baseline,
            speed,
            play,
            settings.snapshot_interval_s,
            journal,
        )
        self._thread = threading.Thread(target=self._run, name=f"session-{session_id}", daemon=True)

    @property
    def published(self) -> Published:
        """What the worker last published (any thread)."""
        return self.publisher.published

    def info(self) -> SessionInfo:
        """Where the session is, as last published (any thread)."""
        return self.published.info

    def start(self) -> Session:
        """Start the worker thread; it builds the engines first."""
        self._thread.start()
        return self

    # --- any thread: enqueue, never touch the engine ---
    def submit(
        self, action: str, value: Any = None, timeout_s: float = 5.0, input_seq: int | None = None
    ) -> Future:
        """Queue a command for the worker; SessionBusy when the queue stays full."""
        if self._closing.is_set():
            raise SessionConflict(f"session {self.id} is closed")
        command = Command(action, value, input_seq=input_seq)
        self.last_active = time.monotonic()
        try:
            self._commands.put(command, timeout=timeout_s)
        except queue.Full:
            raise SessionBusy(
                f"session {self.id} is busy: {self._commands.maxsize} commands are waiting"
            ) from None
        return command.future

    def _duplicate(self, input_seq: int | None) -> Future | None:
        """A done future if the sender already sent ``input_seq`` (call under the lock)."""
        if input_seq is None or input_seq > self.last_seq:
            return None
        future: Future = Future()
        future.set_result(DUPLICATE)
        return future

    def control(self, control: Control, input_seq: int | None = None) -> Future:
        """Replay control (or ``finish`` for live sessions); the future gives the new info."""
        if control.type != "undo" and self.live != (control.type == "finish"):
            kind = "live" if self.live else "replaying a tour file"
            raise SessionConflict(f"session {self.id} is {kind}: {control.type!r} does not apply")
        with self._input_lock:
            if done := self._duplicate(input_seq):
                return done
            future = self.submit("control", control, input_seq=input_seq)
            self._finished = self._finished or control.type == "finish"
            self.last_seq = self.last_seq if input_seq is None else input_seq
        return future

    def undo_last_utterance(self, input_seq: int | None = None) -> Future:
        """Take back the guide's last utterance not yet undone (any thread: the viewer's
        button, the input socket's ``undo``, the REST route); journaled like a control. The
        future gives the new info, or fails (also an ``error`` event) if nothing is left."""
        future = self.control(UndoControl(), input_seq)
        future.add_done_callback(lambda done: self._report_refusal(done, "undo"))
        return future

    def query(self, fn: Callable[[ReplayDriver], Any]) -> Future:
        """Run ``fn(driver)`` on the worker thread (exports read the engine there)."""
        return self.submit("query", fn)

    def accept_input(self, message: Input, input_seq: int | None = None) -> Future:
        """Check a sensor message or utterance fits the session, then queue it; the future
        fails with the worker's reason if it refuses it (also sent as an ``error`` event).
        ``input_seq``: the sender's number for it; a number already taken is not applied
        again (the future gives ``DUPLICATE``)."""
        if not self.live and not isinstance(message, UtteranceMessage | UtteranceInput):
            raise SessionConflict(
                f"session {self.id} replays a tour file: only utterances "
                f"may be sent, not {message.type}"
            )
        if not isinstance(message, UtteranceInput):
            check_message(message)
        with self._input_lock:
            if done := self._duplicate(input_seq):
                return done
            if self._finished:
                raise SessionConflict(f"session {self.id} is finished: input is refused")
            beams = self.source.header.laser.beam_count
            # a scan with its own geometry was checked against it when it was parsed
            own = isinstance(message, ScanMessage) and message.laser is not None
            if isinstance(message, ScanMessage) and not own and len(message.ranges) != beams:
                raise SessionConflict(
                    f"scan: {len(message.ranges)} ranges, the header's laser has {beams} beams"
                )
            t = message.t if self.live else None
            if t is not None:
                check_time(message.type, t, self.last_input_t, self.horizon_s)
            future = self.submit("feed", message, input_seq=input_seq)
            self._last_input_t = self._last_input_t if t is None else max(self._last_input_t, t)
            self.last_seq = self.last_seq if input_seq is None else input_seq
        future.add_done_callback(lambda done: self._report_refusal(done, message.type))
        return future

    def _report_refusal(self, done: Future, message_type: str) -> None:
        error = done.exception()
        if isinstance(error, SemanticMapsError):
            self.hub.publish(self.error_event(str(error), message_type))

    @property
    def last_input_t(self) -> float | None:
        """Time (s) of the latest message taken or fed; None before the first."""
        t = max(self._last_input_t, self.info().t or -math.inf)
        return t if math.isfinite(t) else None

    def error_event(self, reason: str, message_type: str | None = None) -> ErrorEvent:
        """An ``error`` event of this session, for a socket to send back."""
        return self.publisher.error_event(reason, message_type)

    def stop(self, drain: bool = False, timeout_s: float = 10.0) -> None:
        """Ask the worker to stop after the command it is running; ``drain``: only once it
        has applied (and journaled) every command queued before, waiting at most
        ``timeout_s`` for room in a full queue. New commands are refused from now on."""
        self._drain = drain
        self._closing.set()
        try:
            self._commands.put(Command("stop"), timeout=timeout_s if drain else None, block=drain)
        except queue.Full:
            self._drain = False  # the worker sees _closing after its current command

    def join(self, timeout_s: float = 10.0) -> None:
        """Wait for the worker to end (at most ``timeout_s``), then tell subscribers."""
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        self.hub.publish(CLOSED)

    def close(self, timeout_s: float = 10.0) -> None:
        """Stop the worker now (queued commands are dropped) and tell subscribers."""
        self.stop()
        self.join(timeout_s)

    # --- the worker thread ---
    def restored(self, last_input_t: float | None, finished: bool, last_seq: int) -> Session:
        """Take the clock of a journal being re-fed (before the worker starts)."""
        self._last_input_t = -math.inf if last_input_t is None else last_input_t
        self._finished, self.last_seq = finished and self.live, last_seq
        return self

    def _run(self) -> None:
        if self._backlog:
            self._guard(lambda: refeed(self.driver, self._backlog))
            self._backlog = []
        else:
            self._guard(self.driver.build)
        while not (self._closing.is_set() and not self._drain):
            try:
                if not self._next():
                    break
            except Exception as error:  # noqa: BLE001 - supervision: this session fails alone
                log.exception("session %s failed", self.id)
                self.driver.fail(error)
        self.driver.close()
        self.journal.close()

    def _next(self) -> bool:
        """Wait for a command or the next message's time, and act; False on ``stop``."""
        wait_s = self.driver.wait_s()
        if wait_s is None:
            self._guard(self.driver.publish_if_dirty)
        try:
            command = (
                self._commands.get(timeout=wait_s) if wait_s != 0 else self._commands.get_nowait()
            )
        except queue.Empty:
            self._guard(self.driver.advance)
            return True
        if command.action == "stop":
            command.future.set_result(None)
            return False
        self._execute(command)
        return True

    def _execute(self, command: Command) -> None:
        try:
            result = self.driver.handle(command.action, command.value, command.input_seq)
        except Exception as error:  # noqa: BLE001 - reported to the caller
            if command.action != "query" and not isinstance(error, SemanticMapsError):
                self.driver.fail(error)
            command.future.set_exception(error)
        else:
            command.future.set_result(result)

    def _guard(self, step: Callable[[], Any]) -> None:
        try:
            step()
        except Exception as error:  # noqa: BLE001 - an engine failure ends this session only
            log.exception("session %s failed", self.id)
            self.driver.fail(error)

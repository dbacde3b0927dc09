"""Sessions: one tour being mapped, driven by one worker thread through a bounded queue.

A session's ``ReplayDriver`` owns an ``Engine`` (and a baseline engine fed the same
messages). Only the worker thread touches them: web handlers and viewer callbacks enqueue
commands (a message, an utterance, play, pause, step, seek, speed, a query) and read what
the worker published through the session's ``Publisher``: an immutable ``Published``
(snapshots + ``SessionInfo``), swapped in one assignment, and events on its ``EventHub``.
Scene sinks (the viser frontend) get every published snapshot with the events since the
previous one, on the worker thread. ``SessionManager`` (``app.session.manager``) makes them.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any

from app.session.driver import ReplayDriver
from app.session.errors import SessionBusy, SessionConflict
from app.session.events import CLOSED
from app.session.protocol import Control, ErrorEvent, SessionInfo
from app.session.publisher import Published, Publisher
from app.session.scene import SceneSink
from app.session.tour_sources import TourSource
from app.settings import Settings
from core.config import EngineConfig
from core.errors import SemanticMapsError
from core.tours.format import Message, ScanMessage, UtteranceMessage

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Command:
    """One request for the worker; its future gets the result or the error."""

    action: str  # feed | control | query | stop
    value: Any = None
    future: Future = field(default_factory=Future)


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
    ) -> None:
        self.id, self.source, self.config = session_id, source, config
        self.live = source.kind == "live"
        self.publisher = Publisher(session_id, sinks)
        self.hub = self.publisher.hub
        self._commands: queue.Queue[Command] = queue.Queue(settings.queue_size)
        self._input_lock, self._last_input_t = threading.Lock(), -math.inf
        self._closing = threading.Event()
        self.driver = ReplayDriver(
            self.publisher, source, config, baseline, speed, play, settings.snapshot_interval_s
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
    def submit(self, action: str, value: Any = None, timeout_s: float = 5.0) -> Future:
        """Queue a command for the worker; SessionBusy when the queue stays full."""
        if self._closing.is_set():
            raise SessionConflict(f"session {self.id} is closed")
        command = Command(action, value)
        try:
            self._commands.put(command, timeout=timeout_s)
        except queue.Full:
            raise SessionBusy(
                f"session {self.id} is busy: {self._commands.maxsize} commands are waiting"
            ) from None
        return command.future

    def control(self, control: Control) -> Future:
        """Replay control (or ``finish`` for live sessions); the future gives the new info."""
        if self.live != (control.type == "finish"):
            kind = "live" if self.live else "replaying a tour file"
            raise SessionConflict(f"session {self.id} is {kind}: {control.type!r} does not apply")
        return self.submit("control", control)

    def query(self, fn: Callable[[ReplayDriver], Any]) -> Future:
        """Run ``fn(driver)`` on the worker thread (exports read the engine there)."""
        return self.submit("query", fn)

    def accept_input(self, message: Message) -> Message:
        """Check a sensor message or utterance fits the session, then queue it."""
        if not self.live and not isinstance(message, UtteranceMessage):
            raise SessionConflict(
                f"session {self.id} replays a tour file: only utterances "
                f"may be sent, not {message.type}"
            )
        with self._input_lock:
            beams = self.source.header.laser.beam_count
            # a scan with its own geometry was checked against it when it was parsed
            own = isinstance(message, ScanMessage) and message.laser is not None
            if isinstance(message, ScanMessage) and not own and len(message.ranges) != beams:
                raise SessionConflict(
                    f"scan: {len(message.ranges)} ranges, the header's laser has {beams} beams"
                )
            if self.live and message.t < self._last_input_t:
                raise SessionConflict(
                    f"{message.type}: time {message.t} is before the previous"
                    f" message's {self._last_input_t}"
                )
            self.submit("feed", message)
            self._last_input_t = max(self._last_input_t, message.t)
        return message

    @property
    def last_input_t(self) -> float | None:
        """Time (s) of the latest message taken or fed; None before the first."""
        t = max(self._last_input_t, self.info().t or -math.inf)
        return t if math.isfinite(t) else None

    def error_event(self, reason: str, message_type: str | None = None) -> ErrorEvent:
        """An ``error`` event of this session, for a socket to send back."""
        return self.publisher.error_event(reason, message_type)

    def close(self, timeout_s: float = 10.0) -> None:
        """Stop the worker (after the command it is running) and tell subscribers."""
        self._closing.set()
        try:
            self._commands.put_nowait(Command("stop"))
        except queue.Full:
            pass  # the worker sees _closing after its current command
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        self.hub.publish(CLOSED)

    # --- the worker thread ---
    def _run(self) -> None:
        self._guard(self.driver.build)
        while not self._closing.is_set():
            wait_s = self.driver.wait_s()
            if wait_s is None:
                self._guard(self.driver.publish_if_dirty)
            try:
                command = (
                    self._commands.get(timeout=wait_s)
                    if wait_s != 0
                    else self._commands.get_nowait()
                )
            except queue.Empty:
                self._guard(self.driver.advance)
                continue
            if command.action == "stop":
                command.future.set_result(None)
                break
            self._execute(command)
        self.driver.close()

    def _execute(self, command: Command) -> None:
        try:
            result = self.driver.handle(command.action, command.value)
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

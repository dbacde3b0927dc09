"""Sessions: one tour being mapped, driven by one worker thread through a bounded queue.

A session owns an ``Engine`` (and a baseline engine fed the same messages). Only its worker
thread touches them: web handlers and viewer callbacks enqueue commands (a message, an
utterance, play, pause, step, seek, speed, a query) and read what the worker published:
an immutable ``Published`` (snapshots + ``SessionInfo``), swapped in one assignment, and
events on the session's ``EventHub``. Scene sinks (the viser frontend) get every published
snapshot with the events since the previous one, on the worker thread.
"""

from __future__ import annotations

import logging
import math
import queue
import shutil
import tempfile
import threading
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.session.driver import EMPTY_SNAPSHOT, ReplayDriver
from app.session.events import CLOSED, EventHub
from app.session.protocol import Control, ErrorEvent, SessionInfo, SessionStateEvent, _Event
from app.session.scene import SceneSink, SceneUpdate
from app.session.tour_sources import TourSource
from app.settings import Settings
from core.config import EngineConfig
from core.errors import SemanticMapsError
from core.mapping.snapshot import Snapshot
from core.tours.format import Message, ScanMessage, UtteranceMessage

log = logging.getLogger(__name__)


class SessionNotFound(SemanticMapsError):
    pass


class SessionConflict(SemanticMapsError):
    """The request does not fit the session (replay control on a live session, ...)."""


class SessionBusy(SemanticMapsError):
    """The session's command queue stayed full."""


class SessionLimit(SemanticMapsError):
    pass


@dataclass(frozen=True)
class Published:
    """What the worker last published: read by any thread, never mutated."""

    info: SessionInfo
    snapshot: Snapshot = EMPTY_SNAPSHOT
    baseline: Snapshot | None = None


@dataclass(frozen=True)
class Command:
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
        speed: float = 1.0,
        play: bool = False,
        baseline: bool = True,
    ) -> None:
        self.id, self.source, self.config = session_id, source, config
        self.live = source.kind == "live"
        self.hub = EventHub(session_id)
        self._commands: queue.Queue[Command] = queue.Queue(settings.queue_size)
        self._input_lock, self._last_input_t = threading.Lock(), -math.inf
        self._closing = threading.Event()
        self.driver = ReplayDriver(
            self, source, config, baseline, speed, play, settings.snapshot_interval_s
        )
        self.published = Published(self.driver.info())
        self._thread = threading.Thread(target=self._run, name=f"session-{session_id}", daemon=True)
        self._sinks = sinks

    def info(self) -> SessionInfo:
        return self.published.info

    def start(self) -> Session:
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

    def query(self, fn: Callable[[Any], Any]) -> Future:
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
            if isinstance(message, ScanMessage) and len(message.ranges) != beams:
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
        t = max(self._last_input_t, self.info().t or -math.inf)
        return t if math.isfinite(t) else None

    def error_event(self, reason: str, message_type: str | None = None) -> ErrorEvent:
        return self.hub.make(ErrorEvent, reason=reason, message_type=message_type)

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

    # --- called by the driver on the worker thread ---
    def emit(self, events: Sequence[_Event]) -> None:
        for event in events:
            self.hub.publish(event)

    def state_event(self, reset: bool = False) -> None:
        self.hub.publish(self.hub.make(SessionStateEvent, status=self.published.info, reset=reset))

    def publish(self, info: SessionInfo, update: SceneUpdate | None = None) -> None:
        """Swap in what readers see; with a scene update, hand it to the scene sinks too."""
        if update is None:
            old = self.published
            self.published = Published(info, old.snapshot, old.baseline)
            return
        self.published = Published(info, update.snapshot, update.baseline)
        for sink in self._sinks():
            try:
                sink.publish(update)
            except Exception:  # noqa: BLE001 - a viewer bug must not stop the mapping
                log.exception("scene sink failed for session %s", self.id)


class SessionManager:
    """Creates, lists, finds and deletes sessions; holds the scene sinks they publish to."""

    def __init__(self, settings: Settings, sinks: Sequence[SceneSink] = ()) -> None:
        self.settings = settings
        self._sinks: tuple[SceneSink, ...] = tuple(sinks)
        self._sessions: dict[str, Session] = {}
        self._lock = threading.Lock()
        self._own_dir = settings.sessions_dir is None
        self.sessions_dir = Path(
            settings.sessions_dir or tempfile.mkdtemp(prefix="semantic-maps-sessions-")
        )
        (self.sessions_dir / "uploads").mkdir(parents=True, exist_ok=True)

    def add_sink(self, sink: SceneSink) -> None:
        with self._lock:
            self._sinks = (*self._sinks, sink)

    def sinks(self) -> tuple[SceneSink, ...]:
        return self._sinks

    def upload_path(self) -> Path:
        """A fresh file inside the sessions folder for an upload to be written to."""
        return self.sessions_dir / "uploads" / f"{uuid.uuid4().hex}.tour"

    def create(
        self,
        source: TourSource,
        particles: int | None = None,
        seed: int | None = None,
        speed: float = 1.0,
        play: bool = False,
        baseline: bool = True,
    ) -> Session:
        config = EngineConfig(
            particles=particles or self.settings.particles,
            seed=self.settings.seed if seed is None else seed,
        )
        with self._lock:
            if len(self._sessions) >= self.settings.max_sessions:
                raise SessionLimit(f"at most {self.settings.max_sessions} sessions; delete one")
            session = Session(
                uuid.uuid4().hex[:12],
                source,
                config,
                self.settings,
                self.sinks,
                speed,
                play,
                baseline,
            )
            self._sessions[session.id] = session
        return session.start()

    def list(self) -> list[Session]:
        with self._lock:
            return list(self._sessions.values())

    def get(self, session_id: str) -> Session:
        with self._lock:
            session = self._sessions.get(session_id)
        if session is None:
            raise SessionNotFound(f"no session {session_id!r}")
        return session

    def delete(self, session_id: str) -> None:
        session = self.get(session_id)
        with self._lock:
            self._sessions.pop(session_id, None)
        session.close()
        path = session.source.path
        if path is not None and path.parent == self.sessions_dir / "uploads":
            path.unlink(missing_ok=True)

    def close(self) -> None:
        for session in self.list():
            self.delete(session.id)
        if self._own_dir:
            shutil.rmtree(self.sessions_dir, ignore_errors=True)

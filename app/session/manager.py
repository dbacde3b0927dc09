"""SessionManager: creates, restores, lists, finds, reaps and deletes sessions; holds their
scene sinks.

Sessions live in the settings' data folder: ``sessions/<id>/journal.jsonl`` for each (see
``app.session.journal``) and ``uploads/`` for uploaded tours. On start every journal found
there is restored; uploads no journal names are deleted. Shutting down stops the sessions and
keeps their files; deleting a session removes them. Sessions made while ``pinning()`` (the
server's own, from ``serve``) are not journaled or reaped, and with tokens not deletable.
Finished and failed sessions give up their slot to a new session, and are reaped after
``finished_ttl_s``; any other session idle for ``idle_ttl_s`` is reaped too, with its files:
by a background thread every ``reap_every_s``, and whenever a session is made.
"""

from __future__ import annotations

import logging
import shutil
import threading
import time
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from app.session.errors import SessionForbidden, SessionLimit, SessionNotFound
from app.session.journal import JOURNAL_NAME, NULL_JOURNAL, Journal, read_records
from app.session.restore import clock_of, making_of, making_record
from app.session.scene import SceneSink
from app.session.session import Session
from app.session.tour_sources import TourSource
from app.settings import Settings
from core.config import EngineConfig, Mode
from core.errors import SemanticMapsError

log = logging.getLogger(__name__)
ENDED = ("finished", "failed")


class SessionManager:
    """Creates, lists, finds and deletes sessions; holds the scene sinks they publish to."""

    def __init__(self, settings: Settings, sinks: Sequence[SceneSink] = ()) -> None:
        self.settings = settings
        self._sinks: tuple[SceneSink, ...] = tuple(sinks)
        self._sessions: dict[str, Session] = {}
        self._pinned: set[str] = set()
        self._pinning = False
        self._lock = threading.Lock()
        self.data_dir = settings.data_folder()
        self.sessions_dir = self.data_dir  # the older name
        for folder in ("uploads", "sessions"):
            (self.data_dir / folder).mkdir(parents=True, exist_ok=True)
        self._closed = threading.Event()
        self._reaper = threading.Thread(target=self._reap_every, name="reaper", daemon=True)
        self._reaper.start()

    def add_sink(self, sink: SceneSink) -> None:
        """Publish every session's updates to ``sink`` too (the viewer, once it is up)."""
        with self._lock:
            self._sinks = (*self._sinks, sink)

    def sinks(self) -> tuple[SceneSink, ...]:
        """The scene sinks now (sessions ask on every publish, so late sinks count)."""
        return self._sinks

    def upload_path(self) -> Path:
        """A fresh file inside the data folder for an upload to be written to."""
        return self.data_dir / "uploads" / f"{uuid.uuid4().hex}.tour"

    @contextmanager
    def pinning(self) -> Iterator[None]:
        """Sessions made inside are the server's own: not journaled or reaped (see delete)."""
        self._pinning = True
        try:
            yield
        finally:
            self._pinning = False

    def check_capacity(self) -> None:
        """SessionLimit unless a new session fits (ended sessions give their slot up)."""
        self.reap()
        with self._lock:
            sessions = [s for s in self._sessions.values() if s.id not in self._pinned]
        if len(sessions) < self.settings.max_sessions:
            return
        ended = [s for s in sessions if s.info().state in ENDED]
        if not ended:
            raise SessionLimit(f"at most {self.settings.max_sessions} sessions; delete one")
        self._remove(min(ended, key=lambda s: s.last_active).id)

    def create(
        self,
        source: TourSource,
        particles: int | None = None,
        seed: int | None = None,
        speed: float | str = 1.0,
        play: bool = False,
        baseline: bool = True,
        mode: Mode = "semantic",
    ) -> Session:
        """Start a session on ``source`` whose engine makes the run ``mode`` (semantic,
        labels or baseline; ``baseline``: the baseline run beside it); SessionLimit when
        the server holds enough."""
        options = {
            "particles": particles or self.settings.particles,
            "seed": self.settings.seed if seed is None else seed,
            "speed": speed,
            "play": play,
            "baseline": baseline,
            "mode": mode,
        }
        pinned = self._pinning
        if not pinned:
            self.check_capacity()
        session_id = uuid.uuid4().hex[:12]
        journal: Journal = NULL_JOURNAL
        if not pinned:
            journal = Journal(self._journal_path(session_id), self.settings.journal_fsync_s)
            journal.append("session", True, **making_record(session_id, source, options))
        return self._start(session_id, source, options, journal, pinned=pinned)

    def _start(
        self,
        session_id: str,
        source: TourSource,
        options: dict,
        journal: Journal,
        backlog: Sequence[dict] = (),
        pinned: bool = False,
    ) -> Session:
        config = EngineConfig(particles=options["particles"], seed=options["seed"])
        config = config.for_mode(options.get("mode", "semantic"))
        session = Session(
            session_id,
            source,
            config,
            self.settings,
            self.sinks,
            options["speed"],
            options["play"],
            options["baseline"],
            journal,
            backlog,
        )
        if backlog:
            session.restored(*clock_of(list(backlog)))
        with self._lock:
            self._sessions[session.id] = session
            if pinned:
                self._pinned.add(session.id)
        return session.start()

    def restore(self) -> list[Session]:
        """Restore every session journaled in the data folder; delete unclaimed uploads."""
        restored, claimed = [], set()
        for path in sorted((self.data_dir / "sessions").glob(f"*/{JOURNAL_NAME}")):
            records, _ = read_records(path)
            try:
                if not records or records[0]["kind"] != "session":
                    raise SemanticMapsError("the journal has no first record")
                making = making_of(records[0], self.settings.tours_dir())
            except (SemanticMapsError, KeyError, ValueError) as error:
                log.error("%s: cannot restore this session: %s", path, error)
                continue
            claimed.add(making.source.path)
            options = {k: getattr(making, k) for k in ("particles", "seed", "speed", "play")}
            journal = Journal(path, self.settings.journal_fsync_s)
            options["baseline"], options["mode"] = making.baseline, making.mode
            restored.append(self._start(making.id, making.source, options, journal, records))
        for upload in (self.data_dir / "uploads").glob("*"):
            if upload not in claimed:
                upload.unlink(missing_ok=True)
        return restored

    def list(self) -> list[Session]:
        """Every session, in the order they were made."""
        with self._lock:
            return list(self._sessions.values())

    def get(self, session_id: str) -> Session:
        """The session with this id; SessionNotFound if there is none."""
        with self._lock:
            session = self._sessions.get(session_id)
        if session is None:
            raise SessionNotFound(f"no session {session_id!r}")
        return session

    def delete(self, session_id: str) -> None:
        """Stop the session and delete it with its journal and upload. SessionForbidden for
        the server's own session when tokens are set: it is the operator's, no token's (an
        open demo, where everyone holds every role, may delete it)."""
        self.get(session_id)
        if session_id in self._pinned and self.settings.auth_enabled:
            raise SessionForbidden(
                f"session {session_id} is the server's own: it ends when the server stops"
            )
        self._remove(session_id)

    def _remove(self, session_id: str) -> None:
        with self._lock:
            session = self._sessions.pop(session_id, None)
        if session is None:
            return
        session.close()
        shutil.rmtree(self._journal_path(session_id).parent, ignore_errors=True)
        path = session.source.path
        if path is not None and path.parent == self.data_dir / "uploads":
            path.unlink(missing_ok=True)

    def reap(self) -> None:
        """Delete ended sessions idle over ``finished_ttl_s``, others over ``idle_ttl_s``."""
        now = time.monotonic()
        for session in self.list():
            idle_s = now - session.last_active
            ended = session.info().state in ENDED
            ttl = self.settings.finished_ttl_s if ended else self.settings.idle_ttl_s
            if session.id not in self._pinned and idle_s > ttl:
                log.info("session %s reaped after %.0f s idle", session.id, idle_s)
                self._remove(session.id)

    def _reap_every(self) -> None:
        """Reap every ``reap_every_s`` until the manager closes (its background thread)."""
        while not self._closed.wait(self.settings.reap_every_s):
            try:
                self.reap()
            except Exception:  # noqa: BLE001 - reaping again next time beats a dead reaper
                log.exception("reaping sessions failed")

    def close(self, timeout_s: float = 10.0) -> None:
        """Stop every session (server shutdown) once it has applied what is queued, all
        within ``timeout_s``; their journals stay for the next start."""
        self._closed.set()
        sessions = self.list()
        for session in sessions:
            session.stop(drain=True, timeout_s=timeout_s)
        deadline = time.monotonic() + timeout_s
        for session in sessions:
            session.join(max(deadline - time.monotonic(), 0.0))
        with self._lock:
            self._sessions.clear()

    def _journal_path(self, session_id: str) -> Path:
        return self.data_dir / "sessions" / session_id / JOURNAL_NAME

"""SessionManager: creates, lists, finds and deletes sessions; holds their scene sinks.

Uploads are written into the manager's sessions folder (a temporary one unless the
settings name it) and deleted with their session.
"""

from __future__ import annotations

import shutil
import tempfile
import threading
import uuid
from collections.abc import Sequence
from pathlib import Path

from app.session.errors import SessionLimit, SessionNotFound
from app.session.scene import SceneSink
from app.session.session import Session
from app.session.tour_sources import TourSource
from app.settings import Settings
from core.config import EngineConfig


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
        """Publish every session's updates to ``sink`` too (the viewer, once it is up)."""
        with self._lock:
            self._sinks = (*self._sinks, sink)

    def sinks(self) -> tuple[SceneSink, ...]:
        """The scene sinks now (sessions ask on every publish, so late sinks count)."""
        return self._sinks

    def upload_path(self) -> Path:
        """A fresh file inside the sessions folder for an upload to be written to."""
        return self.sessions_dir / "uploads" / f"{uuid.uuid4().hex}.tour"

    def create(
        self,
        source: TourSource,
        particles: int | None = None,
        seed: int | None = None,
        speed: float | str = 1.0,
        play: bool = False,
        baseline: bool = True,
    ) -> Session:
        """Start a session on ``source``; SessionLimit when the server holds enough."""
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
        """Stop the session and forget it; its upload, if any, is deleted too."""
        session = self.get(session_id)
        with self._lock:
            self._sessions.pop(session_id, None)
        session.close()
        path = session.source.path
        if path is not None and path.parent == self.sessions_dir / "uploads":
            path.unlink(missing_ok=True)

    def close(self) -> None:
        """Delete every session (server shutdown); a temporary sessions folder goes too."""
        for session in self.list():
            self.delete(session.id)
        if self._own_dir:
            shutil.rmtree(self.sessions_dir, ignore_errors=True)

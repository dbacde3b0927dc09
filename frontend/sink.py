"""ViewerSink: the scene sink a server publishes snapshots to, and one view per browser.

``publish`` only stores the newest state of a session (``frontend.store``) and marks the
browsers watching it; it returns at once, so the engine's worker never waits for a browser.
One render thread draws each marked browser at most ``max_rate_hz`` times a second, always
the newest state; a browser's own actions (a choice, words it sent) mark only that browser.
Every browser that connects gets its own ``ClientView`` (``frontend.client_view``). Each
session's events also come straight from its event hub (``frontend.live_events``), so an
utterance's outcome shows while the replay is paused, not with the next snapshot.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from threading import Condition, Thread
from typing import Any

import numpy as np
import viser

from app.session.protocol import UtteranceEvent
from app.session.scene import SceneUpdate
from frontend.access import Access, Handshake, handshake_of
from frontend.callbacks import ViewerCallbacks
from frontend.client_view import ClientView
from frontend.history import UtteranceHistory
from frontend.live_events import EventFeed
from frontend.review_view import Download
from frontend.store import SessionView

log = logging.getLogger(__name__)
LIVE_CHECK_S = 1.0  # how often the owner is asked which sessions still exist
SEEK_REDRAW_S = 0.5  # a browser waiting for its seek sees the progress this often


class ViewerSink:
    """Publish target (``SceneSink``) that renders into each connected browser's view."""

    def __init__(
        self,
        server: viser.ViserServer,
        callbacks: ViewerCallbacks | None = None,
        max_rate_hz: float = 5.0,
        access: Access | None = None,
    ) -> None:
        self.server, self.callbacks = server, callbacks or ViewerCallbacks()
        self.access = access or Access()
        self.min_interval_s = 1.0 / max_rate_hz
        self.sessions: dict[str, SessionView] = {}
        self.views: dict[int, ClientView] = {}
        self._live: tuple[str, ...] = ()
        self._live_checked = -np.inf
        self._wake = Condition()  # guards sessions, views and their dirty flags
        self._closed = False
        self.feed = EventFeed(self._events)
        server.on_client_connect(self._connected)
        server.on_client_disconnect(self._disconnected)
        self._thread = Thread(target=self._loop, name="viewer-render", daemon=True)
        self._thread.start()

    # --- browsers ---
    def add_view(
        self,
        key: int,
        gui: viser.GuiApi,
        scene: viser.SceneApi,
        camera: viser.CameraHandle | None = None,
        handshake: Handshake | None = None,
        download: Download | None = None,
    ) -> ClientView:
        """A view for one browser (``key``: its client id); tests may pass a server's gui."""
        view = ClientView(
            gui,
            scene,
            camera,
            self.access,
            handshake or Handshake(),
            self.callbacks,
            self._mark,
            self._history_of,
            download,
        )
        with self._wake:
            self.views[key] = view
            self._mark(view)
        return view

    def _connected(self, client: viser.ClientHandle) -> None:
        client.gui.configure_theme(control_width="large", show_share_button=False)  # no tunnels
        handshake = handshake_of(self.server, client)

        def download(name: str, content: bytes) -> None:
            client.send_file_download(name, content, save_immediately=True)

        view = self.add_view(
            client.client_id, client.gui, client.scene, client.camera, handshake, download
        )
        client.camera.on_update(view.camera_moved)  # a resized canvas reframes the map

    def _disconnected(self, client: viser.ClientHandle) -> None:
        with self._wake:
            self.views.pop(client.client_id, None)

    # --- sessions ---
    def publish(self, update: SceneUpdate) -> None:
        """Take a session's newest state (any thread; returns at once)."""
        with self._wake:
            view = self.sessions.get(update.session_id)
            new = view is None
            if view is None:
                view = self.sessions[update.session_id] = SessionView(update.snapshot)
                self._live_checked = -np.inf  # a new session: list it at once
            view.take(update)
            for client in self.views.values():
                if client.choices.session in (update.session_id, None):
                    self._mark(client)
        if new:
            self._follow(update.session_id)

    def _follow(self, session_id: str) -> None:
        """Subscribe to the session's events (when the owner gives its hub)."""
        try:
            hub = self.callbacks.events_of(session_id)
            if hub is not None:
                self.feed.follow(session_id, hub)
        except Exception:  # noqa: BLE001 - the snapshots' events still arrive
            log.exception("viewer: cannot follow the events of %s", session_id)

    def _events(self, session_id: str, events: Sequence[Any]) -> None:
        """Events straight from a session's hub (the feed's thread)."""
        with self._wake:
            view = self.sessions.get(session_id)
            if view is None:
                return
            view.take_events(events)
            watching = [c for c in self.views.values() if c.choices.session == session_id]
            for client in watching:
                self._mark(client)
        if any(isinstance(event, UtteranceEvent) for event in events):
            for client in watching:  # the guide's rows at once, not at the next frame
                client.show_history_now(view.history)

    def render_now(self) -> None:
        """Draw every browser at once, in this thread (tests, scripts)."""
        self._refresh_live(force=True)
        for view in list(self.views.values()):
            self._render(view)

    def close(self) -> None:
        """Stop the render thread (the viser server keeps running)."""
        with self._wake:
            self._closed = True
            self._wake.notify_all()
        self._thread.join(timeout=2.0)
        self.feed.close()

    def _history_of(self, session_id: str) -> UtteranceHistory:
        with self._wake:
            view = self.sessions.get(session_id)
        return view.history if view is not None else UtteranceHistory()

    def _mark(self, view: ClientView) -> None:
        with self._wake:
            view.dirty = True
            self._wake.notify_all()

    def _refresh_live(self, force: bool = False) -> None:
        """Forget sessions the owner no longer has (deleted ones leave the pickers)."""
        now = time.monotonic()
        if not force and now - self._live_checked < LIVE_CHECK_S:
            return
        self._live_checked = now
        live = self.callbacks.live_sessions()
        with self._wake:
            if live is not None:
                for gone in set(self.sessions) - set(live):
                    del self.sessions[gone]
                    self.feed.forget(gone)
            listed = tuple(self.sessions)
            if listed != self._live:
                self._live = listed
                for view in self.views.values():
                    view.dirty = True

    # --- the render thread ---
    def _loop(self) -> None:
        while True:
            with self._wake:
                if self._closed:
                    return
                due, wait_s = self._due()
                if not due:
                    self._wake.wait(timeout=min(wait_s, LIVE_CHECK_S))
            self._refresh_live()
            for view in due:
                self._render(view)
            for view in list(self.views.values()):
                if not view.dirty:
                    view.scene.flush()  # a grid an update left stale

    def _due(self) -> tuple[list[ClientView], float]:
        """Marked views whose interval has passed, and how long until the next one is due."""
        now, due, wait_s = time.monotonic(), [], 1.0
        for view in self.views.values():
            if view.choices.seeking_to is not None and now - view.last_render > SEEK_REDRAW_S:
                view.dirty = True  # no snapshot comes during a seek: show its progress
            if not view.dirty:
                continue
            left = view.last_render + self.min_interval_s - now
            if left <= 0:
                due.append(view)
            else:
                wait_s = min(wait_s, left)
        return due, wait_s

    def _render(self, view: ClientView) -> None:
        with self._wake:
            view.dirty, view.last_render = False, time.monotonic()
            frame = view.frame(self.sessions, self._live)
        if frame is None:
            return
        try:  # drawn outside the lock: publish never waits for the browser
            view.draw(frame)
        except Exception:  # a bad frame (or a browser gone mid-draw) must not stop the viewer
            log.exception("viewer: render failed")

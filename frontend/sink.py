"""ViewerSink: the scene sink a server publishes snapshots to, and the viewer's GUI.

``publish`` only stores the newest state of a session and wakes the render thread, so
the engine's worker never waits for the browser; the render thread draws at most
``max_rate_hz`` times a second, always the newest state. GUI choices (run, particle,
route, clicked node, session) are viewer state under the same lock.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from threading import Condition, Lock, Thread

import numpy as np
import viser

from app.session.scene import SceneUpdate
from core.mapping.local_maps import LocalMap
from core.mapping.snapshot import ParticleSnapshot, Snapshot
from core.mapping.topology import NoRoute, Route, find_route
from frontend.callbacks import ViewerCallbacks
from frontend.history import HistoryRow, UtteranceHistory
from frontend.panels import GuidePanel, Legend, ReplayPanel, SessionPicker
from frontend.review_panel import ReviewPanel
from frontend.scene import MapScene

log = logging.getLogger(__name__)


@dataclass
class SessionView:
    """The newest of everything published for one session."""

    snapshot: Snapshot
    baseline: Snapshot | None = None
    history: UtteranceHistory = field(default_factory=UtteranceHistory)
    local_maps: Sequence[LocalMap] | None = None
    baseline_local_maps: Sequence[LocalMap] | None = None
    true_path_xy: np.ndarray | None = None
    robot_pose: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Frame:
    """Everything one render draws, taken under the lock and drawn outside it."""

    sessions: tuple[str, ...]
    current: str | None
    snapshot: Snapshot | None
    local_maps: Sequence[LocalMap] | None = None
    particle_index: int | None = None
    true_path_xy: np.ndarray | None = None
    robot_pose: tuple[float, float, float] | None = None
    history: tuple[HistoryRow, ...] = ()
    route_label: str = ""


class ViewerSink:
    """Publish target (``SceneSink``) that renders into a viser server's scene and GUI."""

    def __init__(
        self,
        server: viser.ViserServer,
        callbacks: ViewerCallbacks | None = None,
        max_rate_hz: float = 5.0,
    ) -> None:
        self.server, self.callbacks = server, callbacks or ViewerCallbacks()
        self.min_interval_s = 1.0 / max_rate_hz
        self.scene = MapScene(server)
        self.sessions: dict[str, SessionView] = {}
        self.current: str | None = None
        self.run, self.route_label = "semantic", ""
        self.particle_index: int | None = None
        self.renders = 0
        self._wake = Condition()  # guards sessions and GUI choices; publish only waits on it
        self._render_lock = Lock()  # one frame drawn at a time
        self._dirty, self._closed, self._last_render = False, False, -np.inf
        self._build_gui()
        self.scene.node_click_listeners.append(self._inspect)
        self._thread = Thread(target=self._loop, name="viewer-render", daemon=True)
        self._thread.start()

    def publish(self, update: SceneUpdate) -> None:
        """Take a session's newest state (any thread; returns at once)."""
        if update.progress is not None and update.session_id == (self.current or update.session_id):
            self.show_replay(update.progress, update.playing)
        with self._wake:
            view = self.sessions.get(update.session_id)
            if view is None:
                view = self.sessions[update.session_id] = SessionView(update.snapshot)
            view.snapshot, view.baseline = update.snapshot, update.baseline
            view.history.add(update.events)
            view.local_maps = update.local_maps or view.local_maps
            if update.baseline_local_maps is not None:
                view.baseline_local_maps = update.baseline_local_maps
            if len(update.true_path_xy):
                view.true_path_xy = update.true_path_xy
            view.robot_pose = update.robot_pose
            self.current = self.current or update.session_id
            self._mark_dirty()

    def show_replay(self, fraction: float, playing: bool | None = None) -> None:
        """Move the replay position slider (owner's progress report; never seeks)."""
        self.replay.show_progress(fraction, playing)

    def show_session(self, session_id: str) -> None:
        """Show ``session_id`` from the next frame on."""
        with self._wake:
            self.current = session_id
            self._mark_dirty()

    def render_now(self) -> None:
        """Draw the current state at once, in this thread (tests, scripts)."""
        with self._wake:
            self._dirty = False
            frame = self._take_frame()
        self._draw(frame)

    def close(self) -> None:
        """Stop the render thread (the viser server keeps running)."""
        with self._wake:
            self._closed = True
            self._wake.notify_all()
        self._thread.join(timeout=2.0)

    def _build_gui(self) -> None:
        gui, cb = self.server.gui, self.callbacks
        self.legend = Legend(gui)
        self.picker = SessionPicker(gui, self._picked_session)
        tabs = gui.add_tab_group()
        with tabs.add_tab("Guide"):
            self.guide = GuidePanel(gui, cb.on_utterance)
        with tabs.add_tab("Review"):
            self.review = ReviewPanel(gui, self._set_run, self._set_particle, self._set_route)
        with tabs.add_tab("Replay"):
            self.replay = ReplayPanel(
                gui, cb.on_play, cb.on_pause, cb.on_step, cb.on_seek, cb.on_speed
            )

    def _mark_dirty(self) -> None:
        self._dirty = True
        self._wake.notify_all()

    def _loop(self) -> None:
        while True:
            with self._wake:
                frame = self._next_frame()
                if self._closed:
                    return
            # Drawn outside the lock: publish never waits for the browser.
            try:
                self._draw(frame) if frame is not None else self.scene.flush()
            except Exception:  # a bad frame must not stop the viewer
                log.exception("viewer: render failed")

    def _next_frame(self) -> Frame | None:
        """Wait (lock held) until a frame is due; None after a quiet second (grid flush)."""
        while not self._closed:
            if not self._dirty:
                self._wake.wait(timeout=1.0)
                if not self._dirty:
                    return None
                continue
            wait_s = self._last_render + self.min_interval_s - time.monotonic()
            if wait_s <= 0:
                self._dirty, self._last_render = False, time.monotonic()
                return self._take_frame()
            self._wake.wait(timeout=wait_s)
        return None

    def _take_frame(self) -> Frame:
        view = self.sessions.get(self.current) if self.current else None
        if view is None:
            return Frame(tuple(self.sessions), self.current, None)
        baseline = self.run == "baseline" and view.baseline is not None
        snapshot = view.baseline if baseline and view.baseline is not None else view.snapshot
        local_maps = view.local_maps
        if baseline and view.baseline_local_maps is not None:
            local_maps = view.baseline_local_maps
        index = self.particle_index
        if index is not None and index >= len(snapshot.particles):
            index = None
        return Frame(
            tuple(self.sessions),
            self.current,
            snapshot,
            local_maps,
            index,
            view.true_path_xy,
            view.robot_pose,
            tuple(view.history.rows),
            self.route_label,
        )

    def _draw(self, frame: Frame) -> None:
        with self._render_lock:
            self.picker.show(frame.sessions, frame.current)
            if frame.snapshot is None:
                return
            self.scene.update(
                frame.snapshot,
                frame.local_maps,
                frame.particle_index,
                frame.true_path_xy,
                frame.robot_pose,
            )
            particle = self.scene.particle
            assert particle is not None  # update() just set it
            self.legend.show(self.scene.colours.items())
            self.review.show(frame.snapshot, particle.index)
            self.guide.show_history(frame.history)
            self._draw_route(particle, frame.route_label)
            if self.scene.selected is not None:
                self.review.inspect(particle, self.scene.selected)
            self.renders += 1

    def _draw_route(self, particle: ParticleSnapshot, label: str) -> None:
        route: Route | NoRoute | None = None
        if label:
            try:
                route = find_route(particle, label)
            except NoRoute as refusal:
                route = refusal
        self.scene.show_route(route.nodes if isinstance(route, Route) else ())
        self.review.show_route(label, route)

    def _inspect(self, node_id: int) -> None:
        particle = self.scene.particle
        if particle is not None:
            self.review.inspect(particle, node_id)

    def _set_run(self, run: str) -> None:
        with self._wake:
            self.run = run
            self._mark_dirty()

    def _set_particle(self, index: int | None) -> None:
        with self._wake:
            self.particle_index = index
            self._mark_dirty()

    def _set_route(self, label: str) -> None:
        with self._wake:
            self.route_label = label
            self._mark_dirty()

    def _picked_session(self, session_id: str) -> None:
        self.show_session(session_id)
        self.callbacks.on_select_session(session_id)

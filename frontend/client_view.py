"""One browser's view: its role, its own choices, its panels and its scene.

Each viser client gets a ``ClientView`` with its own GUI (``client.gui``) and scene
(``client.scene``): the session it looks at, semantic or baseline, the particle, the route,
the clicked node, follow-robot and its text boxes are its own. What it may do follows its
role (``frontend.access``): signed out, nothing but the sign-in box; a reviewer, the map and
the review panel; a guide, also the Say box and the replay controls. Controls that are not
built cannot be driven, and every action checks the role again before it reaches the owner.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from threading import Lock
from typing import Any

import viser

from core.errors import SemanticMapsError
from frontend.access import Access, Handshake, Role, api_base_of
from frontend.callbacks import ViewerCallbacks
from frontend.frame import Choices, Frame, draw_route, take_frame
from frontend.history import Echo, UtteranceHistory
from frontend.panels import GuidePanel, Legend, SessionPicker
from frontend.replay_panel import ReplayControls, ReplayPanel
from frontend.review_panel import ReviewPanel
from frontend.review_view import Download, ReviewSide
from frontend.scene import LAYERS, MapScene
from frontend.sign_in import SignInPanel
from frontend.store import SessionView

log = logging.getLogger(__name__)


class ClientView:
    """A browser's panels and scene; ``mark`` asks the sink to redraw it."""

    def __init__(
        self,
        gui: viser.GuiApi,
        scene: viser.SceneApi,
        camera: viser.CameraHandle | None,
        access: Access,
        handshake: Handshake,
        callbacks: ViewerCallbacks,
        mark: Callable[[ClientView], None],
        history_of: Callable[[str], UtteranceHistory],
        download: Download | None = None,
    ) -> None:
        self.gui, self.access, self.handshake = gui, access, handshake
        self.scene_api, self.download = scene, download
        self.callbacks, self._mark, self._history_of = callbacks, mark, history_of
        self.role: Role | None = access.first_role(handshake)
        self.choices, self.echo = Choices(), Echo()
        self.scene = MapScene(scene, camera)
        self.scene.node_click_listeners.append(lambda _node: self._mark(self))
        self.last_render, self.renders, self.dirty = float("-inf"), 0, True
        self.shows: dict[str, bool] = {}  # layer toggles this browser set
        self._drawn_session: str | None = None
        self._canvas: tuple[int, int] | None = None
        self._draw_lock, self._rows_lock = Lock(), Lock()  # taken in this order
        self._frame_taken = self._rows_drawn_at = 0.0
        self.guide: GuidePanel | None = None
        self.review: ReviewPanel | None = None
        self.side: ReviewSide | None = None
        self.build()

    # --- panels ---
    def build(self, message: str = "") -> None:
        """(Re)build the panels for the current role."""
        with self._draw_lock, self._rows_lock:
            self.gui.reset()
            self.guide = self.review = None
            trusted = self.access.trusted(self.handshake)
            if self.access.auth_enabled or not trusted:
                self.sign_in = SignInPanel(self.gui, self.role, trusted, self._token, message)
            if self.role is None:
                return
            self.legend = Legend(self.gui)
            self.follow = self.gui.add_checkbox("Follow robot", initial_value=False)
            self.follow.on_update(lambda _e: self._set(follow=self.follow.value))
            self.picker = SessionPicker(self.gui, lambda chosen: self._set(session=chosen))
            tabs = self.gui.add_tab_group()
            if self.role == "guide":
                with tabs.add_tab("Guide"):
                    api_base = api_base_of(
                        self.handshake, self.callbacks.api_scheme, self.callbacks.api_port
                    )
                    undo = self._undo if self.callbacks.on_undo is not None else None
                    self.guide = GuidePanel(self.gui, self._say, self._refuse, api_base, undo)
            with tabs.add_tab("Review"):
                self.review = ReviewPanel(
                    self.gui,
                    lambda run: self._set(run=run),
                    lambda index: self._set(particle=index),
                    lambda label: self._set(route=label),
                    self._workbench,
                )
                self._layer_toggles()
            with tabs.add_tab("Replay"):
                self.timeline = self.gui.add_html("")
                self.replay = ReplayPanel(self.gui, self._controls())
            self._drawn_session = None
        self._mark(self)

    def _workbench(self) -> None:
        """The reviewer's workbench, under the Run choice (in the Review tab)."""
        if self.side is None:  # the second pane's scene nodes outlive a rebuild
            self.side = ReviewSide(
                self.gui,
                self.scene_api,
                self.scene,
                self.callbacks,
                self._set,
                lambda: (self.choices.session, self.choices.run),
                self.download,
                self._unfollow,
            )
        else:
            self.side.rebuild(self.gui)

    def _layer_toggles(self) -> None:
        with self.gui.add_folder("Layers", expand_by_default=False):
            for name in LAYERS:
                box = self.gui.add_checkbox(name, initial_value=self.shows.get(name, True))
                box.on_update(lambda e, name=name: self._show_layer(name, e.target.value))

    def _show_layer(self, name: str, visible: bool) -> None:
        self.shows[name] = visible
        self.scene.show_layer(name, visible)
        if self.side is not None:
            self.side.show_layer(name, visible)

    def _unfollow(self) -> None:
        self.scene.follow = False
        if self.follow.value:
            self.follow.value = False

    def _undo(self) -> None:
        if self.callbacks.on_undo is not None and self._command(self.callbacks.on_undo):
            self.choices.notice = ""
        if self.choices.notice:
            self.echo.refuse("(undo)", self.choices.notice)
        self._mark(self)

    def _controls(self) -> ReplayControls | None:
        if self.role != "guide":
            return None
        cb = self.callbacks
        return ReplayControls(
            on_play=lambda: None if self._command(cb.on_play) else None,
            on_pause=lambda: None if self._command(cb.on_pause) else None,
            on_step=lambda: None if self._command(cb.on_step) else None,
            on_seek=self._seek,
            on_speed=lambda factor: None if self._command(cb.on_speed, factor) else None,
        )

    def _token(self, token: str) -> None:
        role = self.access.sign_in(self.handshake, token)
        if role is None:
            self.build("that token is not valid")
            return
        self.role = role
        self.build()

    # --- what the browser does ---
    def _set(self, **changes: Any) -> None:
        if self.role is None:
            return
        if "follow" in changes:
            self.scene.follow = bool(changes.pop("follow"))
        for name, value in changes.items():
            setattr(self.choices, name, value)
        self._mark(self)

    def _command(self, action: Callable[..., None], *args: object) -> bool:
        """Run a guide's control on this browser's session; False when refused."""
        session = self.choices.session
        if self.role != "guide" or session is None:
            return False
        try:
            action(session, *args)
        except SemanticMapsError as refusal:
            self.choices.notice = str(refusal)
            self._mark(self)
            return False
        self.choices.notice = ""
        return True

    def _seek(self, fraction: float) -> None:
        if self._command(self.callbacks.on_seek, fraction):
            self.choices.seeking_to = fraction
            self._mark(self)

    def camera_moved(self, camera: viser.CameraHandle) -> None:
        """A browser's camera report: redraw when its canvas changed size (reframing)."""
        size = (camera.image_width, camera.image_height)
        if size != self._canvas:
            self._canvas = size
            self._mark(self)

    def _refuse(self, text: str, reason: str) -> None:
        self.echo.refuse(text, reason)
        self._mark(self)

    def _say(self, text: str) -> None:
        """Hand the words to the owner; the row shows at once ("received" or the refusal)."""
        session = self.choices.session
        if self.role != "guide" or session is None:
            self.echo.refuse(text, "only a guide with a session open may speak")
        else:
            try:
                self.callbacks.on_utterance(session, text)
            except SemanticMapsError as refusal:
                self.echo.refuse(text, str(refusal))
            else:
                self.echo.sent(text, self._history_of(session))
        self.show_history_now(self._history_of(session) if session else UtteranceHistory())
        self._mark(self)

    def show_history_now(self, history: UtteranceHistory) -> None:
        """Redraw the guide's history at once, outside the throttled render: a guide's row
        must not wait for the next frame (any thread)."""
        with self._rows_lock:  # not the draw lock: a draw may be building a grid
            if self.guide is not None:
                self.guide.show_history(self.echo.rows(history))
                self._rows_drawn_at = time.monotonic()

    # --- drawing (the sink's render thread) ---
    def frame(self, sessions: dict[str, SessionView], live: tuple[str, ...]) -> Frame | None:
        """What to draw now (the sink's lock held); None when signed out."""
        if self.role is None:
            return None
        self._frame_taken = time.monotonic()
        choices = self.choices
        if choices.session not in live:
            choices.session = live[0] if live else None
        view = sessions.get(choices.session) if choices.session else None
        if view is not None and choices.seeking_to is not None:
            if view.resets > choices.resets_at_seek:
                choices.seeking_to = None
        elif view is not None:
            choices.resets_at_seek = view.resets
        info = self.callbacks.session_info(choices.session) if choices.session else None
        return take_frame(live, choices, view, self.echo, info)

    def draw(self, frame: Frame) -> None:
        """Bring the panels and the scene up to ``frame``."""
        with self._draw_lock:
            if self.role is None or self.review is None:
                return
            self.picker.show(frame.sessions, frame.current)
            if frame.current != self._drawn_session:
                self.scene.forget()
                if self.side is not None:
                    self.side.forget()
                self.review.clear_inspector()
                self._drawn_session = frame.current
            self.replay.show(frame.info, frame.seeking_to)
            if frame.timeline and self.timeline.content != frame.timeline:
                self.timeline.content = frame.timeline
            if frame.notice:
                self.replay.status.content += f" · refused: {frame.notice}"
            if self.guide is not None:
                self.guide.show_session(frame.current)
                with self._rows_lock:  # unless newer rows were drawn since the frame
                    if self._rows_drawn_at < self._frame_taken:
                        self.guide.show_history(frame.history)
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
            self.legend.show(self.scene.colours.items(frame.snapshot.vocabulary))
            self.review.show(frame.snapshot, particle.index, frame.runs, frame.run)
            if self.side is not None:
                self.side.draw(frame, particle)
            self.review.show_note(frame.note)
            draw_route(self.scene, self.review, particle, frame.route_label)
            if self.scene.selected is not None:
                self.review.inspect(particle, self.scene.selected)
            self.renders += 1

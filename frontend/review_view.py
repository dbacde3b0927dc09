"""One browser's reviewer side: the second pane (another run of the same session drawn beside
the map, in the same scene), the workbench's buttons and the exports.

The second pane is a ``MapScene`` under its own root frame, moved right of the first map
by its width and a gap; the first pane frames both (``MapScene.beside``). Layer toggles
apply to both panes.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
import viser

from core.errors import SemanticMapsError
from core.mapping.snapshot import ParticleSnapshot
from frontend.callbacks import ViewerCallbacks
from frontend.frame import Frame
from frontend.scene import MapScene
from frontend.workbench import Workbench

log = logging.getLogger(__name__)
GAP_M = 8.0  # between the two maps
SHIFT_M = 3.0  # the second pane moves only when its place changes by more (no jitter)

Download = Callable[[str, bytes], None]


class ReviewSide:
    """The second pane, the workbench and the exports of one browser."""

    def __init__(
        self,
        gui: viser.GuiApi,
        scene: viser.SceneApi,
        main: MapScene,
        callbacks: ViewerCallbacks,
        choose: Callable[..., None],
        looking_at: Callable[[], tuple[str | None, str]],
        download: Download | None,
        unfollow: Callable[[], None] = lambda: None,
    ) -> None:
        self.main, self.callbacks, self.download = main, callbacks, download
        self._looking_at = looking_at  # (session, run) this browser shows
        self.twin = MapScene(scene, None, main.colours, root="/beside")
        self.twin.place((0.0, 0.0), visible=False)
        self.shown = False
        main.beside = lambda: self.twin.extent() if self.shown else None
        self._choose, self._unfollow = choose, unfollow
        self.bench = self._bench(gui)

    def _bench(self, gui: viser.GuiApi) -> Workbench:
        exports = self.callbacks.on_export is not None and self.download is not None
        return Workbench(
            gui,
            lambda run: self._choose(beside=run),
            self._fit,
            self._focus,
            self._export if exports else None,
        )

    def _fit(self) -> None:
        self._unfollow()
        self.main.fit()

    def _focus(self, xy: tuple[float, float]) -> None:
        self._unfollow()
        self.main.focus(xy)

    def rebuild(self, gui: viser.GuiApi) -> None:
        """New workbench controls (the browser's panels were rebuilt, e.g. on sign-in)."""
        self.bench = self._bench(gui)

    def show_layer(self, name: str, visible: bool) -> None:
        self.twin.show_layer(name, visible)

    def forget(self) -> None:
        self.twin.forget()

    def draw(self, frame: Frame, particle: ParticleSnapshot) -> None:
        """The workbench's choices and the second pane for ``frame`` (render thread)."""
        self.bench.show_runs(frame.runs, frame.run, frame.beside_run)
        self.bench.show_places(particle)
        if frame.beside is None:
            if self.shown:
                self.shown = False
                self.twin.place(self.twin.offset_xy, visible=False)
                self.main.show_title("")
                self.main.fit()
            return
        index = frame.particle_index
        if index is not None and index >= len(frame.beside.particles):
            index = None
        self.twin.update(frame.beside, frame.local_maps, index)
        self._place()
        if not self.shown:
            self.shown = True
            self.main.fit()
        self.main.show_title(frame.run)
        self.twin.show_title(frame.beside_run)

    def _place(self) -> None:
        """Right of the first map, bottoms aligned."""
        main, twin = self.main.extent(), self.twin.extent()
        if main is None or twin is None:
            return
        local = twin - np.tile(self.twin.offset_xy, 2)
        wanted = (float(main[2] + GAP_M - local[0]), float(main[1] - local[1]))
        if not self.shown or np.hypot(*np.subtract(wanted, self.twin.offset_xy)) > SHIFT_M:
            self.twin.place(wanted)
        else:
            self.twin.place(self.twin.offset_xy)

    def _export(self, kind: str) -> None:
        """Make the export on the owner and send its files to this browser."""
        session, run = self._looking_at()
        if session is None or self.callbacks.on_export is None or self.download is None:
            self.bench.say("no session to export", error=True)
            return
        self.bench.say(f"making {kind} of the {run} run…")
        try:
            files = self.callbacks.on_export(session, kind, run)
        except SemanticMapsError as refusal:
            self.bench.say(str(refusal), error=True)
            return
        except TimeoutError:
            self.bench.say("the session is busy: try again", error=True)
            return
        for name, content in files:
            self.download(name, content)
        names = ", ".join(name for name, _ in files)
        self.bench.say(f"sent {names} ({sum(len(c) for _, c in files) / 1e3:.1f} kB)")

"""The reviewer's workbench: a second run beside the first, fitting the view, the places of
the map (choose one to look at it) and the exports, downloaded through the browser.

Like every panel it only shows values and forwards what its browser did. Exports are made
by the owner (``ViewerCallbacks.on_export``: the same code as the REST exports) and sent to
this browser alone as file downloads.
"""

from __future__ import annotations

import html
from collections.abc import Callable, Sequence

import viser

from core.mapping.snapshot import ParticleSnapshot
from frontend.panels import PAD
from frontend.region_labels import region_names

NONE = "none"
EXPORTS = {  # button: what the owner is asked for
    "result.json": "result",
    "map.pgm + map.yaml": "map",
    "graph.g2o": "g2o",
    "regions.json": "regions",
}
NO_PLACE = "(no place named yet)"


class Workbench:
    """Side by side, fit, places and exports for one browser."""

    def __init__(
        self,
        gui: viser.GuiApi,
        on_beside: Callable[[str], None],
        on_fit: Callable[[], None],
        on_place: Callable[[tuple[float, float]], None],
        on_export: Callable[[str], None] | None,
    ) -> None:
        self.beside = gui.add_dropdown("Beside it", (NONE,), initial_value=NONE)
        self.beside.on_update(
            lambda e: (
                e.client is not None and on_beside("" if e.target.value == NONE else e.target.value)
            )
        )
        self.fit = gui.add_button("Fit map")
        self.fit.on_click(lambda _e: on_fit())
        self.places = gui.add_dropdown("Place", (NO_PLACE,), initial_value=NO_PLACE)
        self.where: dict[str, tuple[float, float]] = {}
        self.places.on_update(lambda e: e.client is not None and self._chosen(on_place))
        self.status = gui.add_html("")
        if on_export is None:  # no exports without an owner that makes them
            return
        with gui.add_folder("Export", expand_by_default=False):
            buttons = gui.add_button_group("Download", tuple(EXPORTS))
            buttons.on_click(lambda e: on_export(EXPORTS[e.target.value]))

    def _chosen(self, on_place: Callable[[tuple[float, float]], None]) -> None:
        xy = self.where.get(self.places.value)
        if xy is not None:
            on_place(xy)

    def show_runs(self, runs: Sequence[str], shown: str, beside: str) -> None:
        """The runs that may go beside the one shown (only when they changed)."""
        options = (NONE, *(run for run in runs if run != shown))
        if tuple(self.beside.options) != options:
            self.beside.options = options
        value = beside if beside in options else NONE
        if self.beside.value != value:
            self.beside.value = value

    def show_places(self, particle: ParticleSnapshot) -> None:
        """The named places of the particle shown, each at its nodes' mean position."""
        where: dict[str, tuple[float, float]] = {}
        for name in region_names(particle):
            key = name.label if name.label not in where else f"{name.label} ({len(where)})"
            where[key] = name.xy
        if list(where) != list(self.where):
            self.places.options = tuple(where) or (NO_PLACE,)
        self.where = where

    def say(self, text: str, error: bool = False) -> None:
        """A line under the buttons: an export sent, or why not."""
        colour = "#d62728" if error else "#555"
        content = f"<div style='font-size:0.8em;color:{colour};{PAD}'>{html.escape(text)}</div>"
        self.status.content = content if text else ""

"""One browser's frame: everything a render draws, taken under the sink's lock and drawn
outside it; and the route a browser asked for, found on the particle it shows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from app.session.protocol import SessionInfo
from core.mapping.local_maps import LocalMap
from core.mapping.snapshot import ParticleSnapshot, Snapshot
from core.mapping.topology import NoRoute, Route, find_route
from frontend.history import Echo, HistoryRow, UtteranceHistory
from frontend.store import SessionView
from frontend.timeline import timeline_html

if TYPE_CHECKING:
    from frontend.review_panel import ReviewPanel
    from frontend.scene import MapScene


@dataclass
class Choices:
    """What this browser chose to look at."""

    session: str | None = None
    run: str = "semantic"
    particle: int | None = None
    route: str = ""
    beside: str = ""  # the run drawn beside the map ("": none)
    seeking_to: float | None = None  # a seek this browser asked for, until the tour re-ran
    resets_at_seek: int = 0
    notice: str = ""  # the owner's refusal of this browser's last control


NO_BASELINE = "this session has no baseline run: the map shows the semantic run"
NO_BASELINE_YET = "the baseline has no map yet: the map shows the semantic run"


@dataclass(frozen=True)
class Frame:
    """What one browser draws next."""

    sessions: tuple[str, ...]
    current: str | None
    snapshot: Snapshot | None = None
    local_maps: Sequence[LocalMap] | None = None
    particle_index: int | None = None
    true_path_xy: np.ndarray | None = None
    robot_pose: tuple[float, float, float] | None = None
    history: tuple[HistoryRow, ...] = ()
    route_label: str = ""
    info: SessionInfo | None = None
    seeking_to: float | None = None
    note: str = ""
    notice: str = ""
    runs: tuple[str, ...] = ("semantic",)  # the runs this session has
    run: str = "semantic"  # the run the map shows
    beside: Snapshot | None = None  # the run shown in the second pane, side by side
    beside_run: str = ""
    timeline: str = ""  # the timeline strip's HTML


def take_frame(
    sessions: tuple[str, ...],
    choices: Choices,
    view: SessionView | None,
    echo: Echo,
    info: SessionInfo | None,
) -> Frame:
    """The frame of ``choices`` over ``view`` (the session's shared state)."""
    if view is None:  # nothing published yet: only this browser's own rows
        rows = echo.rows(UtteranceHistory())
        return Frame(sessions, choices.session, history=rows, info=info, notice=choices.notice)
    view.know(info)
    wants_baseline = choices.run == "baseline"
    chosen = view.run(choices.run)
    shown = choices.run if chosen is not None else view.mode
    snapshot = chosen if chosen is not None else view.snapshot
    local_maps = view.local_maps  # one front end feeds every run: the same local maps
    beside = view.run(choices.beside) if choices.beside and choices.beside != shown else None
    info = info if info is not None else view.info
    span = tuple(info.t_span) if info is not None and info.t_span is not None else None
    strip = timeline_html(
        view.timeline,
        (span[0], span[1]) if span else None,
        info.t if info else None,
        info.nodes if info else 0,
    )
    index = choices.particle
    if index is not None and index >= len(snapshot.particles):
        index = None
    return Frame(
        sessions,
        choices.session,
        snapshot,
        local_maps,
        index,
        view.true_path_xy,
        view.robot_pose,
        echo.rows(view.history),
        choices.route,
        info,
        choices.seeking_to,
        _note(wants_baseline, shown == "baseline", view.has_baseline),
        choices.notice,
        view.runs(),
        shown,
        beside,
        choices.beside if beside is not None else "",
        strip,
    )


def _note(wants_baseline: bool, shows_baseline: bool, has_baseline: bool) -> str:
    if not wants_baseline or shows_baseline:
        return ""
    return NO_BASELINE_YET if has_baseline else NO_BASELINE


def draw_route(
    scene: MapScene, review: ReviewPanel, particle: ParticleSnapshot, label: str
) -> None:
    """Find the route to ``label`` on ``particle`` (core's ``find_route``, as REST does) and
    show it, or why there is none."""
    route: Route | NoRoute | None = None
    if label:
        try:
            route = find_route(particle, label)
        except NoRoute as refusal:
            route = refusal
    scene.show_route(route.nodes if isinstance(route, Route) else ())
    review.show_route(label, route)

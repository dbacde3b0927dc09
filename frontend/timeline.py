"""The replay's timeline: tour time, node numbers, and marks where the guide spoke and where
loops closed, folded from the session's typed events and drawn as one SVG strip.

Marks carry an SVG ``<title>``: the browser shows it when the pointer rests on the mark.
"""

from __future__ import annotations

import html
from collections.abc import Iterable
from dataclasses import dataclass, field

from app.session.protocol import Event, NodeAddedEvent, SessionStateEvent, UtteranceEvent
from frontend import colours as palette
from frontend.panels import PAD

WIDTH, HEIGHT = 360, 54  # the SVG's own units; it is drawn at the panel's width
BAR_Y, BAR_H = 16, 10
SAID_COLOUR, LOOP_COLOUR, DONE_COLOUR = "#d98200", "#1f77e6", "#b9cbe3"


@dataclass
class Timeline:
    """Node times, utterance marks (t, text) and loop closures (t, node, count) of a tour."""

    nodes: list[tuple[float, int]] = field(default_factory=list)  # (t s, node id)
    said: list[tuple[float, str]] = field(default_factory=list)
    loops: list[tuple[float, int, int]] = field(default_factory=list)
    seen: set[int] = field(default_factory=set)
    floor: int = -1  # seq of the last reset
    _typed: set[str] = field(default_factory=set)  # texts already marked

    def add(self, events: Iterable[Event]) -> None:
        """Fold events in (deduplicated by ``seq``); a reset (seek) starts over."""
        for event in events:
            if (
                isinstance(event, SessionStateEvent)
                and event.reset
                and (event.seq or 0) > self.floor
            ):
                for marks in (self.nodes, self.said, self.loops):
                    marks.clear()
                self.seen.clear()
                self._typed.clear()
                self.floor = event.seq or 0
            if (
                event.seq in self.seen
                or (event.seq if event.seq is not None else self.floor) < self.floor
            ):
                continue
            self.seen.add(event.seq)
            if isinstance(event, NodeAddedEvent):
                self.nodes.append((event.t, event.node))
                if event.loop_closures:
                    self.loops.append((event.t, event.node, event.loop_closures))
            elif isinstance(event, UtteranceEvent) and event.status == "received":
                if event.t is not None:
                    self.said.append((event.t, event.text))
                    self._typed.add(event.text)
            elif isinstance(event, UtteranceEvent) and event.node is not None:
                # the tour's own words (no "received": not typed) at their node's time
                made = {node: node_t for node_t, node in self.nodes}
                if event.text not in self._typed and event.node in made:
                    self._typed.add(event.text)
                    self.said.append((made[event.node], event.text))

    def node_at(self, t: float) -> int | None:
        """The newest node made at or before ``t``."""
        made = [node for node_t, node in self.nodes if node_t <= t]
        return max(made) if made else None


def _clock(seconds: float) -> str:
    seconds = max(0.0, seconds)
    return f"{int(seconds // 60)}:{seconds % 60:04.1f}"


def timeline_html(
    timeline: Timeline, span: tuple[float, float] | None, t: float | None, nodes: int
) -> str:
    """The strip over the tour's ``span`` (s; None: the times seen so far), ``t`` marked."""
    times = [x for x, _ in timeline.nodes] + [x for x, _ in timeline.said]
    if span is None:
        if not times and t is None:
            return f"<div style='font-size:0.8em;color:#888;{PAD}'>no timeline yet</div>"
        span = (min(times + [t or 0.0]), max(times + [t or 0.0]))
    start, end = span
    length = max(end - start, 1e-6)

    def x(at: float) -> float:
        return 4 + (WIDTH - 8) * min(max((at - start) / length, 0.0), 1.0)

    parts = [
        f"<rect x='4' y='{BAR_Y}' width='{WIDTH - 8}' height='{BAR_H}' fill='#eee' rx='2'/>",
    ]
    if t is not None:
        parts.append(
            f"<rect x='4' y='{BAR_Y}' width='{x(t) - 4:.1f}' height='{BAR_H}' "
            f"fill='{DONE_COLOUR}' rx='2'/>"
        )
    for at, text in timeline.said:
        cx = x(at)
        parts.append(
            f"<path d='M{cx - 4:.1f},4 L{cx + 4:.1f},4 L{cx:.1f},{BAR_Y - 1}' "
            f"fill='{SAID_COLOUR}'><title>{html.escape(_clock(at - start))}: "
            f"“{html.escape(text)}”</title></path>"
        )
    for at, node, count in timeline.loops:
        cx = x(at)
        parts.append(
            f"<rect x='{cx - 1.5:.1f}' y='{BAR_Y + BAR_H + 1}' width='3' height='8' "
            f"fill='{LOOP_COLOUR}'><title>node {node}, {_clock(at - start)}: {count} loop "
            f"closure{'s' if count > 1 else ''}</title></rect>"
        )
    for k in range(5):  # time and node number at five ticks
        at = start + k * length / 4
        node = timeline.node_at(at) if t is None or at <= t + 1e-6 else None
        anchor = ("start", "middle", "middle", "middle", "end")[k]
        label = _clock(at - start) + (f" n{node}" if node is not None else "")
        parts.append(
            f"<text x='{x(at):.1f}' y='{HEIGHT - 2}' font-size='9' fill='#555' "
            f"text-anchor='{anchor}'>{label}</text>"
        )
    if t is not None:
        parts.append(
            f"<line x1='{x(t):.1f}' y1='{BAR_Y - 3}' x2='{x(t):.1f}' y2='{BAR_Y + BAR_H + 3}' "
            f"stroke='{palette.hex_colour(palette.ROBOT)}' stroke-width='2'/>"
        )
    now = _clock((t or start) - start)
    caption = (
        f"{now} of {_clock(length)} · node {max(nodes - 1, 0) if nodes else '–'} · "
        f"<span style='color:{SAID_COLOUR}'>▼ {len(timeline.said)} said</span> · "
        f"<span style='color:{LOOP_COLOUR}'>▮ {sum(c for *_, c in timeline.loops)} loop "
        "closures</span>"
    )
    return (
        f"<div style='{PAD}'><svg viewBox='0 0 {WIDTH} {HEIGHT}' width='100%' "
        f"preserveAspectRatio='none' role='img' aria-label='timeline'>{''.join(parts)}</svg>"
        f"<div style='font-size:0.8em'>{caption}</div></div>"
    )

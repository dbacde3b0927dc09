"""GUI panels for guides and for replays: what to say, what became of it, replay controls,
the session picker and the map legend.

Panels only show values and forward clicks: every action is a callback from the owner.
Values set from Python (``event.client is None``) never call back, so showing the replay
position does not seek.
"""

from __future__ import annotations

import html
from collections.abc import Callable, Iterable, Sequence

import viser

from frontend import colours as palette
from frontend.history import HistoryRow

HISTORY_LENGTH = 25
STATUS_STYLES = {  # status: (shown as, colour)
    "received": ("received", "#888888"),
    "labelled": ("labelled", "#1e8c3c"),
    "grounded": ("grounded", "#1f77e6"),
    "queued": ("waiting to ground", "#d98200"),
    "not_understood": ("not understood", "#d62728"),
}
NO_SESSION = "(no session yet)"


def history_html(history: Sequence[HistoryRow]) -> str:
    """The newest utterances first, each with its node and what became of it."""
    if not history:
        return "<p style='font-size:0.85em;color:#888'>Nothing said yet.</p>"
    rows = []
    for row in reversed(history[-HISTORY_LENGTH:]):
        shown, colour = STATUS_STYLES.get(row.status, (row.status, "#555"))
        detail = html.escape(row.detail)
        rows.append(
            f"<div style='margin:2px 0;font-size:0.85em'><b>node {row.node}</b> "
            f"“{html.escape(row.text)}” "
            f"<span style='color:{colour};font-weight:600'>{shown}</span>"
            + (f"<br><span style='color:#777'>{detail}</span>" if detail else "")
            + "</div>"
        )
    return "".join(rows)


class GuidePanel:
    """A text box and Send button for the guide, and the history of what was said."""

    def __init__(self, gui: viser.GuiApi, on_utterance: Callable[[str], None]) -> None:
        self.text = gui.add_text("Say", initial_value="", hint="e.g. “this is the gym”")
        self.send = gui.add_button("Send")
        gui.add_markdown("**What was said**")
        self.history = gui.add_html(history_html([]))
        self._on_utterance = on_utterance
        self.send.on_click(lambda _event: self._send())

    def _send(self) -> None:
        text = self.text.value.strip()
        if text:
            self.text.value = ""
            self._on_utterance(text)

    def show_history(self, history: Sequence[HistoryRow]) -> None:
        """Show the rows, newest first."""
        self.history.content = history_html(history)


class ReplayPanel:
    """Play, pause, step, speed and seek; all forwarded to the owner."""

    def __init__(
        self,
        gui: viser.GuiApi,
        on_play: Callable[[], None],
        on_pause: Callable[[], None],
        on_step: Callable[[], None],
        on_seek: Callable[[float], None],
        on_speed: Callable[[float], None],
    ) -> None:
        self.buttons = gui.add_button_group("Replay", ("Play", "Pause", "Step"))
        actions = {"Play": on_play, "Pause": on_pause, "Step": on_step}
        self.buttons.on_click(lambda event: actions[event.target.value]())
        self.speed = gui.add_slider("Speed (x)", min=0.25, max=16.0, step=0.25, initial_value=1.0)
        self.seek = gui.add_slider("Position", min=0.0, max=1.0, step=0.001, initial_value=0.0)
        self.status = gui.add_markdown("")
        self.speed.on_update(lambda event: _from_user(event, on_speed, float(self.speed.value)))
        self.seek.on_update(lambda event: _from_user(event, on_seek, float(self.seek.value)))

    def show_progress(self, fraction: float, playing: bool | None = None) -> None:
        """Move the position slider (does not call on_seek) and say whether it plays."""
        self.seek.value = float(min(max(fraction, 0.0), 1.0))
        if playing is not None:
            self.status.content = "▶ playing" if playing else "⏸ paused"


def _from_user(event: viser.GuiEvent, callback: Callable[[float], None], value: float) -> None:
    if event.client is not None:
        callback(value)


class SessionPicker:
    """A dropdown of the sessions seen so far; choosing one calls back with its id."""

    def __init__(self, gui: viser.GuiApi, on_select: Callable[[str], None]) -> None:
        self.dropdown = gui.add_dropdown("Session", (NO_SESSION,))
        self.dropdown.on_update(lambda event: self._chosen(event, on_select))
        self.sessions: tuple[str, ...] = ()

    def _chosen(self, event: viser.GuiEvent, on_select: Callable[[str], None]) -> None:
        if event.client is not None and self.dropdown.value in self.sessions:
            on_select(self.dropdown.value)

    def show(self, sessions: Iterable[str], current: str | None) -> None:
        """List ``sessions`` (only when they changed) and select ``current``."""
        sessions = tuple(sessions)
        if sessions != self.sessions:
            self.sessions = sessions
            self.dropdown.options = sessions or (NO_SESSION,)
        if current is not None and current in sessions:
            self.dropdown.value = current


def legend_html(labels: list[tuple[str, palette.RGB]]) -> str:
    """Swatches of the label colours, then the edge kinds, truth, robot and route."""

    def swatch(colour: palette.RGB, text: str, round_: bool = True) -> str:
        shape = "border-radius:50%;width:10px;height:10px" if round_ else "width:16px;height:4px"
        return (
            f"<span style='display:inline-flex;align-items:center;margin:1px 8px 1px 0;"
            f"font-size:0.85em'><span style='display:inline-block;{shape};margin-right:4px;"
            f"background:{palette.hex_colour(colour)}'></span>{html.escape(text)}</span>"
        )

    nodes = [swatch(colour, label) for label, colour in labels]
    nodes.append(swatch(palette.UNLABELLED, "no language"))
    lines = [
        swatch(palette.edge_colour(kind), f"{kind} edge", False)
        for kind in ("temporal", "metric", "semantic")
    ]
    lines += [
        swatch(palette.TRUE_PATH, "true path (dashed)", False),
        swatch(palette.ROUTE, "route", False),
        swatch(palette.ROBOT, "robot"),
    ]
    return f"<div>{''.join(nodes)}</div><div>{''.join(lines)}</div>"


class Legend:
    """The label colours met so far and the map's other marks."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.html = gui.add_html(legend_html([]))
        self._shown: list[tuple[str, palette.RGB]] = []

    def show(self, labels: list[tuple[str, palette.RGB]]) -> None:
        """Redraw the legend when the labels changed."""
        if labels != self._shown:
            self._shown = list(labels)
            self.html.content = legend_html(labels)

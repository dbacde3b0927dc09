"""GUI panels for guides: what to say, what became of it, the session picker and the legend.

Panels only show values and forward what their browser did: every action is a callback
from the owner. Values set from Python (``event.client is None``) never call back.
"""

from __future__ import annotations

import html
from collections.abc import Callable, Iterable, Sequence
from urllib.parse import quote

import viser

from frontend import colours as palette
from frontend.callbacks import MAX_UTTERANCE_CHARS
from frontend.history import HistoryRow

HISTORY_LENGTH = 25
STATUS_STYLES = {  # status: (shown as, colour)
    "received": ("received", "#888888"),
    "labelled": ("labelled", "#1e8c3c"),
    "grounded": ("grounded", "#1f77e6"),
    "queued": ("waiting to ground", "#d98200"),
    "not_understood": ("not understood", "#d62728"),
    "refused": ("refused", "#d62728"),
    "undone": ("undone", "#777777"),
}
NO_SESSION = "(no session yet)"
PENDING_DETAIL = {  # why a row waits: words are parsed with the node they were heard at
    "received": "parsed when the robot's current node is finished (while paused: Step or Play)",
}
PAD = "padding:0 var(--mantine-spacing-xs)"  # viser's own inset; raw HTML has none
HELP = (
    f"<details style='font-size:0.8em;{PAD}'><summary>What can I say?</summary>"
    "Where the robot is: <i>this is the gym</i>, <i>we are in the kitchen</i>.<br>"
    "Where another place is: <i>the lab is down the hallway</i>, <i>the elevators are "
    "across the lobby</i>, <i>the kitchen is near the lounge</i>, <i>past</i>, "
    "<i>through</i>, <i>beyond</i>, <i>at the end of</i>, <i>next to</i>, "
    f"<i>away from</i>.<br>Enter sends; at most {MAX_UTTERANCE_CHARS} characters.</details>"
)


def history_html(history: Sequence[HistoryRow]) -> str:
    """The newest utterances first, each with its node and what became of it."""
    if not history:
        return f"<p style='font-size:0.85em;color:#888;{PAD}'>Nothing said yet.</p>"
    rows = []
    for row in reversed(history[-HISTORY_LENGTH:]):
        shown, colour = STATUS_STYLES.get(row.status, (row.status, "#555"))
        detail = html.escape(row.detail or PENDING_DETAIL.get(row.status, ""))
        where = f"<b>node {row.node}</b> " if row.node is not None else ""
        rows.append(
            f"<div style='margin:2px 0;font-size:0.85em;{PAD}'>{where}"
            f"“{html.escape(row.text)}” "
            f"<span style='color:{colour};font-weight:600'>{shown}</span>"
            + (f"<br><span style='color:#777'>{detail}</span>" if detail else "")
            + "</div>"
        )
    return "".join(rows)


def microphone_html(api_base: str | None, session_id: str | None) -> str:
    """The Guide tab's link to the microphone page (``/guide`` on the API's own address,
    not viser's) for this session. It never carries a token: with tokens set the page asks
    for the guide token itself, so the link may be shown and copied freely."""
    style = f"font-size:0.85em;{PAD}"
    if api_base is None or session_id is None:
        return f"<p style='{style};color:#888'>Microphone: open <code>/guide</code> on the API.</p>"
    url = f"{api_base.rstrip('/')}/guide?session={quote(session_id, safe='')}"
    return (
        f"<p style='{style}'><a href='{html.escape(url, quote=True)}' target='_blank' "
        "rel='noopener'>Speak instead: open the microphone page</a></p>"
    )


def too_long(text: str) -> str | None:
    """Why ``text`` may not be said (None: it may)."""
    if len(text) > MAX_UTTERANCE_CHARS:
        return f"too long: {len(text)} characters, at most {MAX_UTTERANCE_CHARS}"
    return None


class GuidePanel:
    """A text box that sends on Enter or Send, a help text, and the history of what was said.

    ``on_say(text)`` gets the stripped words (at most ``MAX_UTTERANCE_CHARS``; longer ones
    are refused here through ``on_refused(text, reason)``). ``api_base`` (the API's URL,
    e.g. ``https://host:8000``) lets ``show_session`` link the session's microphone page.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        on_say: Callable[[str], None],
        on_refused: Callable[[str, str], None],
        api_base: str | None = None,
        on_undo: Callable[[], None] | None = None,
    ) -> None:
        with gui.add_form(None) as self.form:  # a form: Enter in the text box submits it
            self.text = gui.add_text("Say", initial_value="", hint="e.g. “this is the gym”")
            self.send = gui.add_button("Send")
        self.undo: viser.GuiButtonHandle | None = None
        if on_undo is not None:  # takes back the guide's last words (the owner's undo)
            self.undo = gui.add_button("Undo my last words", color="gray")
            self.undo.on_click(lambda _event: on_undo())
        gui.add_html(HELP)
        self.api_base = api_base
        self.microphone = gui.add_html(microphone_html(api_base, None))
        gui.add_markdown("**What was said**")
        self.history = gui.add_html(history_html([]))
        self._on_say, self._on_refused = on_say, on_refused
        self.send.on_click(lambda _event: self._send())
        self.form.on_submit(lambda event: event.client is not None and self._send())

    def _send(self) -> None:
        text = self.text.value.strip()
        if not text:
            return
        self.text.value = ""
        reason = too_long(text)
        if reason is not None:
            self._on_refused(text[:80] + "…", reason)
            return
        self._on_say(text)

    def show_session(self, session_id: str | None) -> None:
        """Point the microphone link at ``session_id`` (only when it changed)."""
        content = microphone_html(self.api_base, session_id)
        if content != self.microphone.content:
            self.microphone.content = content

    def show_history(self, history: Sequence[HistoryRow]) -> None:
        """Show the rows, newest first (only when they changed)."""
        content = history_html(history)
        if content != self.history.content:
            self.history.content = content


class SessionPicker:
    """A dropdown of the live sessions; choosing one calls back with its id."""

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
        if current is not None and current in sessions and self.dropdown.value != current:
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
    return f"<div style='{PAD}'><div>{''.join(nodes)}</div><div>{''.join(lines)}</div></div>"


class Legend:
    """The label colours of the map on screen and the map's other marks."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.html = gui.add_html(legend_html([]))
        self.shown: list[tuple[str, palette.RGB]] = []

    def show(self, labels: list[tuple[str, palette.RGB]]) -> None:
        """Redraw the legend when the labels changed."""
        if labels != self.shown:
            self.shown = list(labels)
            self.html.content = legend_html(labels)

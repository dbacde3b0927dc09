"""The replay panel: a readout of where the tour is, and for a guide the controls.

Everyone who may see the map reads the readout (state, tour time, percent, "seeking…"
while a seek re-runs the tour); only a guide gets Play / Pause / Step, the speed slider
and the position slider. Values the browser sends are clamped here before they are
forwarded (the owner clamps again): a slider's range is a wish of the page, not a limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import viser

from app.session.protocol import SessionInfo
from frontend.callbacks import SPEED_RANGE, clamp_fraction, clamp_speed

STATE_TEXT = {  # marks from the Latin-1 / geometric shapes ranges every browser font has
    "playing": "▶ playing",
    "paused": "‖ paused",
    "finished": "■ finished",
    "live": "● live",
    "failed": "× failed",
    "closed": "closed",
}


@dataclass(frozen=True)
class ReplayControls:
    """What the guide's buttons and sliders ask for (already clamped)."""

    on_play: Callable[[], None]
    on_pause: Callable[[], None]
    on_step: Callable[[], None]
    on_seek: Callable[[float], None]
    on_speed: Callable[[float], None]


def progress_of(info: SessionInfo) -> float | None:
    """How far through its tour file a session is, 0..1 (None: live or unknown)."""
    if info.t_span is None or info.t is None:
        return None
    start, end = info.t_span
    return 1.0 if end <= start else clamp_fraction((info.t - start) / (end - start))


def readout(info: SessionInfo | None, seeking_to: float | None = None) -> str:
    """One line: state, tour time of its span, percent, and nodes; or the seek underway."""
    if info is None:
        return "no session yet"
    if seeking_to is not None:
        at = progress_of(info)
        where = f": at {100 * at:.0f} %, {info.nodes} nodes" if at is not None else ""
        return f"… seeking to {100 * seeking_to:.0f} % (the tour re-runs from its start){where}"
    state = STATE_TEXT.get(info.state, info.state)
    if info.state == "failed" and info.error:
        return f"{state}: {info.error}"
    fraction = progress_of(info)
    if fraction is None or info.t_span is None or info.t is None:
        return f"{state} · {info.nodes} nodes"
    elapsed, total = info.t - info.t_span[0], info.t_span[1] - info.t_span[0]
    return (
        f"{state} · {_clock(elapsed)} of {_clock(total)} ({100 * fraction:.0f} %) · "
        f"{info.nodes} nodes · {info.speed}×"
    )


def _clock(seconds: float) -> str:
    seconds = max(0.0, seconds)
    return f"{int(seconds // 60)}:{seconds % 60:04.1f}"


class ReplayPanel:
    """The readout, and with ``controls`` the guide's buttons and sliders."""

    def __init__(self, gui: viser.GuiApi, controls: ReplayControls | None) -> None:
        self.status = gui.add_markdown("no session yet")
        self.controls = controls
        self.seek: viser.GuiSliderHandle[float] | None = None
        if controls is None:
            return
        buttons = gui.add_button_group("Replay", ("Play", "Pause", "Step"))
        actions = {"Play": controls.on_play, "Pause": controls.on_pause, "Step": controls.on_step}
        buttons.on_click(lambda event: actions[event.target.value]())
        self.speed = gui.add_slider(
            "Speed (x)", min=SPEED_RANGE[0], max=SPEED_RANGE[1], step=0.25, initial_value=1.0
        )
        self.seek = gui.add_slider("Position", min=0.0, max=1.0, step=0.001, initial_value=0.0)
        self.speed.on_update(
            lambda event: (
                event.client is not None and controls.on_speed(clamp_speed(self.speed.value))
            )
        )
        self.seek.on_update(
            lambda event: (
                event.client is not None and controls.on_seek(clamp_fraction(self.seek.value))
            )
        )

    def show(self, info: SessionInfo | None, seeking_to: float | None = None) -> None:
        """The readout, and the position slider at the session's place (never seeks)."""
        text = readout(info, seeking_to)
        if self.status.content != text:
            self.status.content = text
        speed = info.speed if info is not None else None
        if self.seek is not None and isinstance(speed, int | float) and SPEED_RANGE[0] <= speed:
            shown = min(float(speed), SPEED_RANGE[1])  # the session's speed, set from anywhere
            if abs(self.speed.value - shown) > 1e-6:
                self.speed.value = shown
        fraction = progress_of(info) if info is not None else None
        if self.seek is not None and fraction is not None and seeking_to is None:
            if abs(self.seek.value - fraction) > 1e-4:
                self.seek.value = fraction

"""What the viewer asks of its owner: the guide's words, the replay controls, the sessions.

Every callback names the session its browser is looking at (each browser chooses its own)
and runs on a viser worker thread, never the engine's: an owner hands the request to its
session worker (a queue), it does not touch engine state here. A callback refuses by
raising ``SemanticMapsError``; the viewer shows the message to that browser only.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from app.session.events import EventHub
from app.session.protocol import SessionInfo

# The viewer refuses longer words before they leave the browser: a guide's sentence is far
# shorter, and 500 characters keep the history readable. Never above the session layer's
# own bound (app.session.limits.MAX_UTTERANCE_CHARS), which refuses every input path.
MAX_UTTERANCE_CHARS = 500
SPEED_RANGE = (0.25, 16.0)  # replay speed, x real time: the slider's range, enforced


def _ignore(*_args: object) -> None:
    return None


def _no_sessions() -> Sequence[str] | None:
    return None


def _no_info(_session_id: str) -> SessionInfo | None:
    return None


def _no_hub(_session_id: str) -> EventHub | None:
    return None


@dataclass(frozen=True)
class ViewerCallbacks:
    """All optional; each defaults to doing nothing. ``live_sessions`` returns the ids that
    still exist (None: unknown), so deleted sessions leave the picker; ``session_info`` a
    session's newest ``SessionInfo`` for the replay readout (None: the events' last one)."""

    on_utterance: Callable[[str, str], None] = _ignore  # (session id, the guide's text)
    on_play: Callable[[str], None] = _ignore
    on_pause: Callable[[str], None] = _ignore
    on_step: Callable[[str], None] = _ignore  # one message / node forward
    on_seek: Callable[[str, float], None] = _ignore  # fraction of the tour, 0..1
    on_speed: Callable[[str, float], None] = _ignore  # within SPEED_RANGE
    live_sessions: Callable[[], Sequence[str] | None] = _no_sessions
    session_info: Callable[[str], SessionInfo | None] = _no_info
    # Where the API listens, for the Guide tab's link to its microphone page: the browser's
    # own host name (from its handshake) with this port and scheme. None: no link.
    api_port: int | None = None
    api_scheme: str = "http"
    # A session's event hub, subscribed to read its events as they happen (None: only
    # the snapshots' events, so outcomes show with the next snapshot).
    events_of: Callable[[str], EventHub | None] = _no_hub
    # (session, kind, run) -> files [(name, bytes)]; kind: result, map, g2o, regions.
    # None: no export buttons.
    on_export: Callable[[str, str, str], Sequence[tuple[str, bytes]]] | None = None
    # Take back the guide's last utterance of a session. None: no undo button.
    on_undo: Callable[[str], None] | None = None


def clamp_speed(factor: float) -> float:
    """``factor`` inside ``SPEED_RANGE`` (a NaN becomes 1x): what a client sends is a wish."""
    if factor != factor:  # NaN
        return 1.0
    return min(max(float(factor), SPEED_RANGE[0]), SPEED_RANGE[1])


def clamp_fraction(fraction: float) -> float:
    """A seek position inside 0..1 (a NaN becomes 0)."""
    if fraction != fraction:
        return 0.0
    return min(max(float(fraction), 0.0), 1.0)

"""What the viewer asks of its owner: the guide's words and the replay controls.

Every callback runs on a viser worker thread, never the engine's: an owner hands the
request to its session worker (a queue), it does not touch engine state here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass


def _ignore(*_args: object) -> None:
    return None


@dataclass(frozen=True)
class ViewerCallbacks:
    """All optional; each defaults to doing nothing."""

    on_utterance: Callable[[str], None] = _ignore  # the guide's text, stripped
    on_play: Callable[[], None] = _ignore
    on_pause: Callable[[], None] = _ignore
    on_step: Callable[[], None] = _ignore  # one message / node forward
    on_seek: Callable[[float], None] = _ignore  # fraction of the tour, 0..1
    on_speed: Callable[[float], None] = _ignore  # replay speed, x real time
    on_select_session: Callable[[str], None] = _ignore  # a session id

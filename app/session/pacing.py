"""Replay pacing: when the next message of a tour is due on the wall clock.

A message at tour time t is due at ``wall_0 + (t - t_0) / speed`` after play starts; the
anchor ``(wall_0, t_0)`` is dropped on every control and re-taken when processing falls
more than ``MAX_LAG_S`` behind, so a slow stretch never makes the replay race to catch up.
Speed ``inf`` plays as fast as possible.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

MAX_LAG_S = 1.0


class Pacer:
    """Wall-clock deadlines for tour times at one speed (worker thread only).

    ``speed``: tour seconds per wall second (inf: no waiting); ``clock``: monotonic seconds.
    """

    def __init__(self, speed: float, clock: Callable[[], float] = time.monotonic) -> None:
        self.speed, self._clock = speed, clock
        self._anchor: tuple[float, float] | None = None

    def reanchor(self) -> None:
        """Start timing afresh from the next message (after a control or a rebuild)."""
        self._anchor = None

    def wait_s(self, t: float) -> float:
        """Seconds until the message at tour time ``t`` (s) is due; 0: feed it now."""
        if math.isinf(self.speed):
            return 0
        now = self._clock()
        if self._anchor is None:
            self._anchor = (now, t)
        due = self._anchor[0] + (t - self._anchor[1]) / self.speed
        if now - due > MAX_LAG_S:
            self._anchor = (now, t)
            return 0
        return max(due - now, 0)

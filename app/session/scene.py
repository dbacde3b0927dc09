"""What a session hands its scene sinks (the viewer): one typed ``SceneUpdate`` per publish.

The session layer produces updates on its worker thread; a sink (``frontend.ViewerSink``)
must return at once. The viewer may import this module and ``app.session.protocol`` (the
typed events), never the server.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from app.session.protocol import Event
from core.mapping.local_maps import LocalMap
from core.mapping.snapshot import Snapshot


@dataclass(frozen=True)
class SceneUpdate:
    """A session's newest state, as a scene draws it.

    ``events`` are those since the previous update; ``local_maps`` is one per node (the
    occupancy grid is built from them); ``true_path_xy`` (m, 2) is the tour's ground truth
    so far, moved onto the top particle; ``robot_pose`` is the top particle's newest node
    (x m, y m, theta rad); ``progress`` (0..1) and ``playing`` describe a replay.
    """

    session_id: str
    snapshot: Snapshot
    baseline: Snapshot | None = None
    events: tuple[Event, ...] = ()
    local_maps: Sequence[LocalMap] = ()
    baseline_local_maps: Sequence[LocalMap] | None = None
    true_path_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    robot_pose: tuple[float, float, float] | None = None
    progress: float | None = None
    playing: bool | None = None


class SceneSink(Protocol):
    """Receives every update a session publishes, on that session's worker thread."""

    def publish(self, update: SceneUpdate) -> None: ...


class NullSceneSink:
    """The headless sink: nobody is watching."""

    def publish(self, update: SceneUpdate) -> None:
        return None

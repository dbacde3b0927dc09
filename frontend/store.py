"""What every browser shares: the newest published state of each session.

``SessionView`` holds one session's newest snapshots, local maps, truth, robot pose, its
utterance history and its last ``SessionInfo``; browsers only read it (under the sink's
lock) and keep their own choices in ``frontend.client_view``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from app.session.protocol import SessionInfo, SessionStateEvent
from app.session.scene import SceneUpdate
from core.mapping.local_maps import LocalMap
from core.mapping.snapshot import Snapshot
from frontend.history import UtteranceHistory


@dataclass
class SessionView:
    """The newest of everything published for one session."""

    snapshot: Snapshot
    baseline: Snapshot | None = None
    history: UtteranceHistory = field(default_factory=UtteranceHistory)
    local_maps: Sequence[LocalMap] | None = None
    baseline_local_maps: Sequence[LocalMap] | None = None
    true_path_xy: np.ndarray | None = None
    robot_pose: tuple[float, float, float] | None = None
    info: SessionInfo | None = None
    resets: int = 0  # seeks that re-ran the tour, as session_state events said
    has_baseline: bool = False  # any baseline was ever published for this session

    def take(self, update: SceneUpdate) -> None:
        """Fold in one update (the publisher's worker thread, under the sink's lock)."""
        self.snapshot, self.baseline = update.snapshot, update.baseline
        self.has_baseline = self.has_baseline or update.baseline is not None
        self.history.add(update.events)
        for event in update.events:
            if isinstance(event, SessionStateEvent):
                self.info = event.status
                self.resets += int(event.reset)
        if update.local_maps or self.local_maps is None:
            self.local_maps = update.local_maps
        if update.baseline_local_maps is not None:
            self.baseline_local_maps = update.baseline_local_maps
        if len(update.true_path_xy):
            self.true_path_xy = update.true_path_xy
        elif update.snapshot.node_count == 0:
            self.true_path_xy = None  # back before the first node: no path yet
        self.robot_pose = update.robot_pose

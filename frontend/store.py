"""What every browser shares: the newest published state of each session.

``SessionView`` holds one session's newest snapshots (one per run it has: semantic, labels
only, baseline), local maps, truth, robot pose, its utterance history, its timeline and its
last ``SessionInfo``; browsers only read it (under the sink's lock) and keep their own
choices in ``frontend.client_view``. Events come with the snapshots and, sooner, from the
session's event hub (``frontend.live_events``): both are folded, deduplicated by ``seq``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from app.session.protocol import Event, SessionInfo, SessionStateEvent
from app.session.scene import SceneUpdate
from core.mapping.local_maps import LocalMap
from core.mapping.snapshot import Snapshot
from frontend.history import UtteranceHistory
from frontend.timeline import Timeline

RUN_NAMES = ("semantic", "labels", "baseline")  # the runs a session may have, in this order


@dataclass
class SessionView:
    """The newest of everything published for one session."""

    snapshot: Snapshot
    baseline: Snapshot | None = None
    history: UtteranceHistory = field(default_factory=UtteranceHistory)
    timeline: Timeline = field(default_factory=Timeline)
    mode: str = "semantic"  # the run of the session's own engine (its info says which)
    local_maps: Sequence[LocalMap] | None = None
    baseline_local_maps: Sequence[LocalMap] | None = None
    true_path_xy: np.ndarray | None = None
    robot_pose: tuple[float, float, float] | None = None
    info: SessionInfo | None = None
    resets: int = 0  # seeks that re-ran the tour, as session_state events said
    has_baseline: bool = False  # any baseline was ever published for this session
    reset_seqs: set[int] = field(default_factory=set)  # resets counted (both paths carry them)

    def run(self, name: str) -> Snapshot | None:
        """The newest snapshot of run ``name`` (None: none published)."""
        if name == self.mode:
            return self.snapshot
        return self.baseline if name == "baseline" else None

    def runs(self) -> tuple[str, ...]:
        """The runs this session has published: its own, and the baseline beside it."""
        present = {self.mode} | ({"baseline"} if self.has_baseline else set())
        return tuple(name for name in RUN_NAMES if name in present)

    def know(self, info: SessionInfo | None) -> None:
        """The session's newest info (its run's name among them)."""
        if info is not None:
            self.info, self.mode = info, info.mode

    def take_events(self, events: Iterable[Event]) -> None:
        """Fold events in: history, timeline, state (under the sink's lock)."""
        events = tuple(events)
        self.history.add(events)
        self.timeline.add(events)
        for event in events:
            if isinstance(event, SessionStateEvent):
                self.know(event.status)
                if event.reset and event.seq not in self.reset_seqs:
                    self.reset_seqs.add(event.seq)
                    self.resets += 1

    def take(self, update: SceneUpdate) -> None:
        """Fold in one update (the publisher's worker thread, under the sink's lock)."""
        self.snapshot, self.baseline = update.snapshot, update.baseline
        self.has_baseline = self.has_baseline or update.baseline is not None
        self.take_events(update.events)
        if update.local_maps or self.local_maps is None:
            self.local_maps = update.local_maps
        if update.baseline_local_maps is not None:
            self.baseline_local_maps = update.baseline_local_maps
        if len(update.true_path_xy):
            self.true_path_xy = update.true_path_xy
        elif update.snapshot.node_count == 0:
            self.true_path_xy = None  # back before the first node: no path yet
        self.robot_pose = update.robot_pose

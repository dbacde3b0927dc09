"""What a session hands its scene sinks (the viewer): one typed ``SceneUpdate`` per publish.

The session layer produces updates on its worker thread; a sink (``frontend.ViewerSink``)
must return at once. The viewer may import this module and ``app.session.protocol`` (the
typed events), never the server.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from app.session.protocol import Event, SessionInfo
from core.evaluation.ground_truth import TruthRecorder
from core.evaluation.metrics import path_in_estimate
from core.mapping.engine import Engine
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


def true_path_in_estimate(
    truth: TruthRecorder, node_t: Sequence[float], estimated_xy: np.ndarray
) -> np.ndarray:
    """The true path so far (m, 2), moved onto the estimate as the plots do.

    ``estimated_xy`` (n, 2) are the top particle's node positions, ``node_t`` their times
    (s); each node is paired with the first true pose at or after its time.
    """
    path = np.array(truth.poses).reshape(-1, 3)[:, :2]
    if not len(path) or not len(estimated_xy):
        return np.zeros((0, 2))
    index = np.clip(np.searchsorted(truth.times, node_t), 0, len(path) - 1)
    return path_in_estimate(path, path[index], estimated_xy)


def true_path_of(truth: TruthRecorder, engine: Engine | None, snapshot: Snapshot) -> np.ndarray:
    """The true path so far (m, 2) on the snapshot's top particle; empty before a node."""
    if engine is None or not snapshot.particles:
        return np.zeros((0, 2))
    estimated_xy = snapshot.top.poses()[:, :2]
    node_t = [node.t for node in engine.nodes[: len(estimated_xy)]]
    return true_path_in_estimate(truth, node_t, estimated_xy)


def scene_update(
    info: SessionInfo,
    snapshot: Snapshot,
    baseline: Snapshot | None,
    events: Sequence[Any],
    engine: Engine | None,
    with_baseline: bool,
    truth: TruthRecorder,
) -> SceneUpdate:
    """What a scene needs: the snapshots, new events, local maps, true path, robot pose."""
    maps = tuple(node.local_map for node in engine.nodes) if engine else ()
    robot = snapshot.top.nodes[-1].pose if snapshot.particles and snapshot.top.nodes else None
    return SceneUpdate(
        session_id=info.id,
        snapshot=snapshot,
        baseline=baseline,
        events=tuple(events),
        local_maps=maps,
        baseline_local_maps=maps if with_baseline else None,
        true_path_xy=true_path_of(truth, engine, snapshot),
        robot_pose=robot,
        progress=info.message_index / max(info.messages_total or 1, 1),
        playing=info.state == "playing",
    )


class SceneSink(Protocol):
    """Receives every update a session publishes, on that session's worker thread."""

    def publish(self, update: SceneUpdate) -> None: ...


class NullSceneSink:
    """The headless sink: nobody is watching."""

    def publish(self, update: SceneUpdate) -> None:
        return None

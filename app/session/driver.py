"""The worker side of a session: engines, replay pacing and control, publishing.

Everything here runs on the session's worker thread only. Pacing: a message at tour time t
is due at ``wall_0 + (t - t_0) / speed`` after play starts (re-anchored on every control,
and when processing falls more than ``MAX_LAG_S`` behind); speed ``inf`` plays as fast as
possible. A seek behind the current position rebuilds the engines and re-runs the tour
from its start without events, then sends one ``session_state`` with ``reset``.
"""

from __future__ import annotations

import heapq
import math
import time
from collections import Counter
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from app.session.protocol import (
    Control,
    EdgeInfo,
    EdgesAddedEvent,
    FinishControl,
    LabelsChangedEvent,
    NodeAddedEvent,
    NodeLabel,
    PauseControl,
    PlayControl,
    ResampledEvent,
    SeekControl,
    SessionInfo,
    SpeedControl,
    StepControl,
    UtteranceEvent,
    _Event,
    speed_factor,
)
from app.session.scene import SceneUpdate
from app.session.tour_sources import TourSource
from core.config import EngineConfig
from core.errors import SemanticMapsError
from core.evaluation.metrics import path_in_estimate
from core.mapping.engine import Engine
from core.mapping.snapshot import Snapshot
from core.tours.format import Message, TruePoseMessage, UtteranceMessage

if TYPE_CHECKING:
    from app.session.events import EventHub
    from app.session.session import Session

MAX_LAG_S = 1.0
EMPTY_SNAPSHOT = Snapshot(
    node_count=0, vocabulary=(), particles=(), top_particle=0, topology_groups=()
)


def snapshot_of(engine: Engine) -> Snapshot:
    """The engine's snapshot; the empty one before its first node."""
    return engine.snapshot() if engine.particles else EMPTY_SNAPSHOT


class ReplayDriver:
    """Feeds a session's engines and answers its commands (worker thread only)."""

    def __init__(
        self,
        session: Session,
        source: TourSource,
        config: EngineConfig,
        baseline: bool,
        speed: float | str,
        play: bool,
        snapshot_interval_s: float = 1.0,
    ) -> None:
        self.session, self.source, self.config = session, source, config
        self.snapshot_interval_s, self.with_baseline = snapshot_interval_s, baseline
        self.state = "live" if source.kind == "live" else ("playing" if play else "paused")
        self.speed = speed_factor(speed)
        self.watcher = EngineWatcher(session.hub)
        self.injected: list[UtteranceMessage] = []
        self.engine: Engine | None = None
        self.baseline: Engine | None = None
        self.index, self.t, self.error = 0, None, None
        self._file_stream: Iterator[Message] | None = None
        self._stream: Iterator[Message] = iter(())
        self._pending: Message | None = None
        self._anchor: tuple[float, float] | None = None
        self._dirty, self._last_publish, self._quiet = False, -math.inf, False
        self._events: list[_Event] = []
        self.true_xy: list[tuple[float, float]] = []  # ground truth seen so far (scene layer)
        self.true_t: list[float] = []

    def info(self) -> SessionInfo:
        return SessionInfo(
            id=self.session.id,
            kind=self.source.kind,
            tour=self.source.name,
            state=self.state,
            speed="max" if math.isinf(self.speed) else self.speed,
            particles=self.config.particles,
            nodes=len(self.engine.nodes) if self.engine else 0,
            baseline_nodes=len(self.baseline.nodes) if self.baseline else None,
            t=self.t,
            message_index=self.index,
            messages_total=self.source.messages_total,
            t_span=self.source.t_span,
            error=self.error,
        )

    def build(self) -> None:
        """Fresh engines at the start of the tour (the typed utterances merged back in)."""
        self.close()
        self.engine = Engine(self.source.header, self.config)
        self.baseline = (
            Engine(self.source.header, self.config.for_baseline()) if self.with_baseline else None
        )
        self.watcher.reset()
        self._file_stream = self.source.messages()
        self._stream = heapq.merge(self._file_stream, list(self.injected), key=lambda m: m.t)
        self._pending = next(self._stream, None)
        self.index, self.t, self._anchor, self._dirty, self.true_xy = 0, None, None, True, []
        self.true_t = []
        self.publish(force=True)

    def close(self) -> None:
        if self._file_stream is not None:
            self._file_stream.close()

    def wait_s(self) -> float | None:
        """Seconds until the next message is due while playing; None: idle (wait for input)."""
        if self.state != "playing" or self.engine is None:
            return None
        if self._pending is None or math.isinf(self.speed):
            return 0
        now, t = time.monotonic(), self._pending.t
        if self._anchor is None:
            self._anchor = (now, t)
        due = self._anchor[0] + (t - self._anchor[1]) / self.speed
        if now - due > MAX_LAG_S:
            self._anchor = (now, t)
            return 0
        return max(due - now, 0)

    def advance(self) -> None:
        """Feed the next message of the tour, or finish the tour when there is none."""
        if self._pending is None:
            return self._finish()
        message, self._pending = self._pending, next(self._stream, None)
        self._feed(message)

    def _feed(self, message: Message) -> int:
        finished = self.engine.feed(message)
        if self.baseline is not None:
            self.baseline.feed(message)
        self.index, self.t = self.index + 1, message.t
        if isinstance(message, TruePoseMessage):
            self.true_xy.append((message.x, message.y))
            self.true_t.append(message.t)
        self._emit(self.watcher.after_feed(self.engine, finished))
        if finished:
            self._dirty = True
            self.publish()
        return len(finished)

    def _finish(self) -> None:
        before = len(self.engine.nodes)
        self.engine.finish()
        if self.baseline is not None:
            self.baseline.finish()
        self._emit(self.watcher.after_feed(self.engine, self.engine.nodes[before:]))
        self._dirty = True
        self._set_state("finished")

    # --- commands ---
    def handle(self, action: str, value: Any) -> Any:
        if self.state == "failed" and action != "query":
            raise SemanticMapsError(f"session {self.session.id} failed: {self.error}")
        run = {"query": lambda: value(self), "feed": lambda: self._input(value)}
        return run.get(action, lambda: self._control(value))()

    def _input(self, message: Message) -> SessionInfo:
        if self.state == "finished":
            raise SemanticMapsError(f"session {self.session.id} is finished: input is ignored")
        if isinstance(message, UtteranceMessage):
            if self.source.kind != "live":  # typed during a replay: heard now
                message = message.model_copy(update={"t": max(message.t, self.t or 0.0)})
                self.injected.append(message)
            self._emit(
                [
                    self.session.hub.make(
                        UtteranceEvent, node=None, t=message.t, text=message.text, status="received"
                    )
                ]
            )
        self._feed(message)
        return self.session.info()

    def _control(self, control: Control) -> SessionInfo:
        self._anchor = None
        if isinstance(control, PlayControl):
            self._set_state(
                "playing" if self._pending is not None or self.state != "finished" else "finished"
            )
        elif isinstance(control, PauseControl):
            self._set_state("paused" if self.state == "playing" else self.state)
        elif isinstance(control, SpeedControl):
            self.speed = speed_factor(control.factor)
            self._set_state(self.state)
        elif isinstance(control, StepControl):
            self._step(control.nodes)
        elif isinstance(control, SeekControl):
            self._seek(control.node, control.t)
        elif isinstance(control, FinishControl) and self.state != "finished":
            self._finish()
        return self.session.published.info

    def _step(self, nodes: int) -> None:
        target = len(self.engine.nodes) + nodes
        while len(self.engine.nodes) < target and self.state != "finished":
            self.advance()
        self._set_state("paused" if self.state != "finished" else "finished")

    def _seek(self, node: int | None, t: float | None) -> None:
        behind = (
            len(self.engine.nodes) > node if node is not None else self.t is not None and t < self.t
        )
        resume = "playing" if self.state == "playing" else "paused"
        self._quiet = True
        try:
            if behind:
                self.build()
            while self._pending is not None and (
                len(self.engine.nodes) <= node if node is not None else self._pending.t <= t
            ):
                self.advance()
        finally:
            self._quiet = False
        self._dirty = True
        end = "finished" if self.state == "finished" else "paused"
        self._set_state(resume if self._pending is not None else end, reset=True)

    def fail(self, error: BaseException) -> None:
        self.error = f"{type(error).__name__}: {error}"
        self._dirty = False  # keep the last good snapshots: the engine may be inconsistent
        self._emit([self.session.error_event(f"the session failed: {self.error}")])
        self._set_state("failed")

    # --- publishing ---
    def _emit(self, events: list[_Event]) -> None:
        if events and not self._quiet:
            self.session.emit(events)
            self._events += events

    def _set_state(self, state: str, reset: bool = False) -> None:
        self.state = state
        self.publish(force=True)
        self.session.state_event(reset)

    def publish_if_dirty(self) -> None:
        if self._dirty:
            self.publish(force=True)

    def publish(self, force: bool = False) -> None:
        """Snapshots for readers and sinks: at most every snapshot_interval_s while playing."""
        now = time.monotonic()
        if self._quiet or (not force and now - self._last_publish < self.snapshot_interval_s):
            self.session.publish(self.info())
            return
        old = self.session.published
        snapshot = snapshot_of(self.engine) if self.engine and self._dirty else old.snapshot
        baseline = snapshot_of(self.baseline) if self.baseline and self._dirty else old.baseline
        self._last_publish, self._dirty = now, False
        events, self._events = self._events, []
        info = self.info()
        self.session.publish(info, self._scene_update(info, snapshot, baseline, events))

    def _scene_update(
        self, info: SessionInfo, snapshot: Snapshot, baseline: Snapshot | None, events: list
    ) -> SceneUpdate:
        """What a scene needs: the snapshots, new events, local maps, true path, robot pose."""
        maps = tuple(node.local_map for node in self.engine.nodes) if self.engine else ()
        robot = snapshot.top.nodes[-1].pose if snapshot.particles and snapshot.top.nodes else None
        return SceneUpdate(
            session_id=self.session.id,
            snapshot=snapshot,
            baseline=baseline,
            events=tuple(events),
            local_maps=maps,
            baseline_local_maps=maps if self.baseline else None,
            true_path_xy=self._true_path_in_estimate(snapshot),
            robot_pose=robot,
            progress=info.message_index / max(info.messages_total or 1, 1),
            playing=self.state == "playing",
        )

    def _true_path_in_estimate(self, snapshot: Snapshot) -> np.ndarray:
        """The true path so far, moved onto the top particle (as the plots do)."""
        path = np.array(self.true_xy).reshape(-1, 2)
        if not self.engine or not len(path) or not snapshot.particles:
            return np.zeros((0, 2))
        estimated = snapshot.top.poses()[:, :2]
        times = [node.t for node in self.engine.nodes[: len(estimated)]]
        index = np.clip(np.searchsorted(self.true_t, times), 0, len(path) - 1)
        return path_in_estimate(path, path[index], estimated)


class EngineWatcher:
    """Diffs an engine's state after each message into events (worker thread only)."""

    def __init__(self, hub: EventHub) -> None:
        self.hub = hub
        self.reset()

    def reset(self) -> None:
        """Forget what was seen: the engine was rebuilt (a seek re-ran the tour)."""
        self._language_seen = 0
        self._edges: Counter = Counter()
        self._labels: dict[int, str | None] = {}

    def after_feed(self, engine, finished: list) -> list[_Event]:
        """Events for the nodes ``engine.feed`` just finished and any new language."""
        events: list[_Event] = []
        for node, timing in zip(finished, engine.timings[-len(finished) :] if finished else ()):
            events.append(
                self.hub.make(
                    NodeAddedEvent,
                    node=node.id,
                    t=node.t,
                    T_odom_node=tuple(float(v) for v in node.T_odom_node),
                    points=len(node.local_map),
                    latency_ms=timing.latency_ms,
                    loop_closures=timing.loop_closures,
                    resampled=timing.resampled,
                )
            )
            if timing.resampled:
                events.append(
                    self.hub.make(ResampledEvent, node=node.id, particles=len(engine.particles))
                )
        if finished:
            events += self._edges_added(engine, finished[-1].id)
            events += self._labels_changed(engine, finished[-1].id)
        events += self.language(engine)
        return events

    def language(self, engine) -> list[_Event]:
        fresh = engine.language[self._language_seen :]
        self._language_seen = len(engine.language)
        return [
            self.hub.make(
                UtteranceEvent,
                node=e.node,
                t=None,
                text=e.text,
                status=e.status,
                clauses=list(e.clauses),
                detail=e.detail,
            )
            for e in fresh
        ]

    def _edges_added(self, engine, node: int) -> list[_Event]:
        now = Counter((e.i, e.j, e.kind) for p in engine.particles for e in p.edges)
        new, self._edges = sorted(key for key in now if key not in self._edges), now
        edges = [EdgeInfo(i=i, j=j, kind=kind, particles=now[(i, j, kind)]) for i, j, kind in new]
        return [self.hub.make(EdgesAddedEvent, node=node, edges=edges)] if edges else []

    def _labels_changed(self, engine, node: int) -> list[_Event]:
        vocabulary = engine.vocabulary.labels
        if not vocabulary or not engine.particles:
            return []
        labels = max(engine.particles, key=lambda p: p.log_weight).labels
        evidence, p = labels.evidence(len(vocabulary)), labels.distributions(len(vocabulary))
        best = np.argmax(p, axis=1)
        changed = []
        for k in range(len(evidence)):
            label = vocabulary[best[k]] if evidence[k].max() > 0 else None
            if self._labels.get(k) != label:
                self._labels[k] = label
                changed.append(NodeLabel(node=k, label=label, probability=float(p[k, best[k]])))
        return (
            [
                self.hub.make(
                    LabelsChangedEvent, node=node, vocabulary=list(vocabulary), labels=changed
                )
            ]
            if changed
            else []
        )

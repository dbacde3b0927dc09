"""EngineWatcher: what changed in an engine after each message, as the protocol's events.

The engine reports nodes and language; edges and labels it holds per particle, so the
watcher remembers what it last saw (edge keys over all particles, each node's likeliest
label in the heaviest particle) and reports the difference.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from app.session.events import EventHub
from app.session.protocol import (
    EdgeInfo,
    EdgesAddedEvent,
    LabelsChangedEvent,
    NodeAddedEvent,
    NodeLabel,
    ResampledEvent,
    UtteranceEvent,
    _Event,
)
from core.mapping.engine import Engine
from core.mapping.nodes import Node
from core.mapping.particles import EdgeKind


class EngineWatcher:
    """Diffs an engine's state after each message into events (worker thread only)."""

    def __init__(self, hub: EventHub) -> None:
        self.hub = hub
        self.reset()

    def reset(self) -> None:
        """Forget what was seen: the engine was rebuilt (a seek re-ran the tour)."""
        self._language_seen = 0
        self._edges: Counter[tuple[int, int, EdgeKind]] = Counter()
        self._labels: dict[int, str | None] = {}

    def after_feed(self, engine: Engine, finished: list[Node]) -> list[_Event]:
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
            events += self.labels_changed(engine, finished[-1].id)
        events += self.language(engine)
        return events

    def language(self, engine: Engine) -> list[_Event]:
        """``utterance`` events for what the engine heard since the last call."""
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

    def _edges_added(self, engine: Engine, node: int) -> list[_Event]:
        now = Counter((e.i, e.j, e.kind) for p in engine.particles for e in p.edges)
        new, self._edges = sorted(key for key in now if key not in self._edges), now
        edges = [EdgeInfo(i=i, j=j, kind=kind, particles=now[(i, j, kind)]) for i, j, kind in new]
        return [self.hub.make(EdgesAddedEvent, node=node, edges=edges)] if edges else []

    def labels_changed(self, engine: Engine, node: int) -> list[_Event]:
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
        if not changed:
            return []
        return [
            self.hub.make(
                LabelsChangedEvent, node=node, vocabulary=list(vocabulary), labels=changed
            )
        ]

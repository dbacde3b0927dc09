"""What a session shows the world: its event hub, the last ``Published`` state, scene sinks.

The driver publishes through a ``Publisher`` on the worker thread and reads nothing else of
its session; web handlers and the viewer read ``published`` and subscribe to ``hub`` from
any thread. ``published`` is swapped in one assignment, so readers never see half of it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from app.session.events import EventHub
from app.session.protocol import ErrorEvent, SessionInfo, SessionStateEvent, _Event
from app.session.scene import SceneSink, SceneUpdate
from core.mapping.engine import Engine
from core.mapping.snapshot import Snapshot

log = logging.getLogger(__name__)

EMPTY_SNAPSHOT = Snapshot(
    node_count=0, vocabulary=(), particles=(), top_particle=0, topology_groups=()
)


def snapshot_of(engine: Engine) -> Snapshot:
    """The engine's snapshot; the empty one before its first node."""
    return engine.snapshot() if engine.particles else EMPTY_SNAPSHOT


@dataclass(frozen=True)
class Published:
    """What the worker last published: read by any thread, never mutated."""

    info: SessionInfo
    snapshot: Snapshot = EMPTY_SNAPSHOT
    baseline: Snapshot | None = None


class Publisher:
    """One session's outlets: events to subscribers, state to readers, updates to sinks."""

    def __init__(self, session_id: str, sinks: Callable[[], Sequence[SceneSink]]) -> None:
        self.session_id = session_id
        self.hub = EventHub(session_id)
        self._sinks = sinks
        self._published: Published | None = None

    @property
    def published(self) -> Published:
        """The newest state; the driver publishes its first one when it is made."""
        if self._published is None:
            raise RuntimeError(f"session {self.session_id} has published nothing yet")
        return self._published

    def emit(self, events: Sequence[_Event]) -> list[_Event]:
        """Hand events to the hub's subscribers, in order; returns them numbered."""
        return [e for e in (self.hub.publish(event) for event in events) if e is not None]

    def error_event(self, reason: str, message_type: str | None = None) -> ErrorEvent:
        """An ``error`` event of this session (not yet sent)."""
        return self.hub.make(ErrorEvent, reason=reason, message_type=message_type)

    def state_event(self, reset: bool = False) -> None:
        """Send a ``session_state`` event with the published info; ``reset``: a seek re-ran."""
        self.hub.publish(self.hub.make(SessionStateEvent, status=self.published.info, reset=reset))

    def publish(self, info: SessionInfo, update: SceneUpdate | None = None) -> None:
        """Swap in what readers see; with a scene update, hand it to the scene sinks too."""
        if update is None:
            old = self._published
            self._published = (
                Published(info, old.snapshot, old.baseline) if old else Published(info)
            )
            return
        self._published = Published(info, update.snapshot, update.baseline)
        for sink in self._sinks():
            try:
                sink.publish(update)
            except Exception:  # noqa: BLE001 - a viewer bug must not stop the mapping
                log.exception("scene sink failed for session %s", self.session_id)

"""Publisher: the one object a driver publishes through (events, state, scene sinks)."""

from __future__ import annotations

import asyncio

import pytest

from app.session.protocol import SessionInfo
from app.session.publisher import EMPTY_SNAPSHOT, Publisher
from app.session.scene import SceneUpdate
from core.mapping.snapshot import Snapshot

INFO = SessionInfo(
    id="p1",
    kind="live",
    tour="t",
    state="live",
    speed=1.0,
    particles=1,
    nodes=0,
    baseline_nodes=None,
    t=None,
    message_index=0,
    messages_total=None,
    t_span=None,
)
ONE_NODE = Snapshot(node_count=1, vocabulary=(), particles=(), top_particle=0, topology_groups=())


class BrokenSink:
    def publish(self, update: SceneUpdate) -> None:
        raise ValueError("viewer bug")


class RecordingSink:
    def __init__(self) -> None:
        self.updates: list[SceneUpdate] = []

    def publish(self, update: SceneUpdate) -> None:
        self.updates.append(update)


def test_nothing_is_read_before_the_first_publish() -> None:
    with pytest.raises(RuntimeError, match="published nothing yet"):
        Publisher("p1", lambda: []).published  # noqa: B018 - the property raises


def test_info_alone_keeps_the_snapshots_and_a_broken_sink_does_not_stop_others() -> None:
    good = RecordingSink()
    publisher = Publisher("p1", lambda: [BrokenSink(), good])
    publisher.publish(INFO)
    assert publisher.published.snapshot is EMPTY_SNAPSHOT
    publisher.publish(INFO, SceneUpdate("p1", ONE_NODE))
    later = INFO.model_copy(update={"t": 3.0})
    publisher.publish(later)
    assert publisher.published.info.t == 3.0 and publisher.published.snapshot is ONE_NODE
    assert [u.snapshot for u in good.updates] == [ONE_NODE]


def test_events_reach_subscribers_in_order_with_increasing_seq() -> None:
    publisher = Publisher("p1", lambda: [])
    publisher.publish(INFO)

    async def watch() -> list:
        queue = publisher.hub.subscribe(asyncio.get_running_loop())
        publisher.emit([publisher.error_event("bad scan", "scan")])
        publisher.state_event(reset=True)
        return [await asyncio.wait_for(queue.get(), 5) for _ in range(2)]

    error, state = asyncio.run(watch())
    assert (error.type, error.reason, error.message_type) == ("error", "bad scan", "scan")
    assert state.type == "session_state" and state.reset and state.status == INFO
    assert error.session == state.session == "p1" and error.seq < state.seq

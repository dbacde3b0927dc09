"""Sessions: one worker thread owns the engines; commands queue; snapshots and events flow."""

from __future__ import annotations

import asyncio
import threading
from pathlib import Path

import numpy as np
import pytest

from app.session.errors import SessionBusy, SessionConflict
from app.session.manager import SessionManager
from app.session.protocol import FinishControl, PlayControl, SeekControl, SpeedControl, StepControl
from app.session.scene import NullSceneSink, SceneUpdate
from app.session.tour_sources import sample_source, upload_source
from app.settings import Settings
from core.tours.format import OdometryMessage, UtteranceMessage

TIMEOUT_S = 60


@pytest.fixture
def manager(tmp_path: Path):
    manager = SessionManager(Settings(particles=3, sessions_dir=tmp_path, snapshot_interval_s=0))
    yield manager
    manager.close()


def stata(manager: SessionManager, **options):
    return manager.create(sample_source("stata_floor1", manager.settings.tours_dir()), **options)


class RecordingSink(NullSceneSink):
    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def publish(self, update: SceneUpdate) -> None:
        self.calls.append((update, threading.current_thread().name))


def test_sinks_get_snapshots_and_layers_on_the_worker_thread(manager: SessionManager) -> None:
    sink = RecordingSink()
    manager.add_sink(sink)
    session = stata(manager)
    session.control(StepControl(nodes=3)).result(TIMEOUT_S)
    update, thread = sink.calls[-1]
    assert update.session_id == session.id and thread == f"session-{session.id}"
    assert update.snapshot.node_count == 3 and update.baseline.node_count == 3
    assert len(update.local_maps) == 3 and update.true_path_xy.shape[1] == 2
    assert update.robot_pose == update.snapshot.top.nodes[-1].pose
    published = [e for call, _ in sink.calls for e in call.events]
    assert [e.node for e in published if e.type == "node_added"] == [0, 1, 2]


def test_events_reach_asyncio_subscribers(manager: SessionManager) -> None:
    session = stata(manager)

    async def watch() -> list:
        queue = session.hub.subscribe(asyncio.get_running_loop())
        future = session.control(StepControl(nodes=2))
        await asyncio.wrap_future(future)
        events = []
        while not queue.empty() or not events or events[-1].type != "session_state":
            events.append(await asyncio.wait_for(queue.get(), TIMEOUT_S))
        return events

    events = asyncio.run(watch())
    kinds = [e.type for e in events]
    assert kinds.count("node_added") == 2 and kinds[-1] == "session_state"
    lobby = [e for e in events if e.type == "utterance"]
    assert lobby[0].text == "This is the elevator lobby" and lobby[0].status == "labelled"


def test_seeking_back_re_runs_the_tour_to_the_same_map(manager: SessionManager) -> None:
    session = stata(manager)
    session.control(StepControl(nodes=6)).result(TIMEOUT_S)
    early = session.published.snapshot
    session.control(StepControl(nodes=6)).result(TIMEOUT_S)
    info = session.control(SeekControl(node=5)).result(TIMEOUT_S)
    assert info.nodes == 6 and info.state == "paused"
    again = session.published.snapshot
    assert np.allclose(again.top.poses(), early.top.poses())
    assert again.to_dict()["topology_groups"] == early.to_dict()["topology_groups"]


def test_play_at_full_speed_to_the_end(manager: SessionManager, square_tour: Path) -> None:
    session = manager.create(upload_source(square_tour, "square"), speed="max")
    session.control(PlayControl()).result(TIMEOUT_S)
    for _ in range(600):
        if session.info().state == "finished":
            break
        threading.Event().wait(0.05)
    info = session.info()
    assert info.state == "finished" and info.message_index == info.messages_total == 125
    assert session.control(PlayControl()).result(TIMEOUT_S).state == "finished"
    assert info.nodes == session.published.snapshot.node_count > 3


def test_an_utterance_typed_during_a_replay_is_heard_now_and_after_a_seek(
    manager: SessionManager,
) -> None:
    session = stata(manager)
    session.control(StepControl(nodes=3)).result(TIMEOUT_S)
    session.accept_input(UtteranceMessage(t=0.0, text="This is the music room"))
    session.control(StepControl(nodes=2)).result(TIMEOUT_S)
    assert "music room" in session.published.snapshot.vocabulary
    session.control(SeekControl(node=0)).result(TIMEOUT_S)
    assert "music room" not in session.published.snapshot.vocabulary
    session.control(SeekControl(node=5)).result(TIMEOUT_S)
    assert "music room" in session.published.snapshot.vocabulary


def test_queries_run_on_the_worker_and_the_queue_is_bounded(tmp_path: Path) -> None:
    manager = SessionManager(Settings(particles=1, sessions_dir=tmp_path, queue_size=1))
    try:
        session = stata(manager, baseline=False)
        assert (
            session.query(lambda driver: threading.current_thread().name).result(TIMEOUT_S)
            == f"session-{session.id}"
        )
        release = threading.Event()
        blocking = session.query(lambda driver: release.wait(TIMEOUT_S))
        while session._commands.qsize():  # the worker has taken the blocking query
            threading.Event().wait(0.01)
        session.control(SpeedControl(factor=2))  # fills the queue of one
        with pytest.raises(SessionBusy, match="busy"):
            session.submit("control", PlayControl(), timeout_s=0.1)
        release.set()
        assert blocking.result(TIMEOUT_S) is True
        assert session.info().baseline_nodes is None
    finally:
        manager.close()


def test_input_that_does_not_fit_the_session_is_refused(manager: SessionManager) -> None:
    session = stata(manager)
    with pytest.raises(SessionConflict, match="only utterances"):
        session.accept_input(OdometryMessage(t=0, x=0, y=0, theta=0))
    with pytest.raises(SessionConflict, match="replaying a tour file"):
        session.control(FinishControl())


def test_deleting_stops_the_worker(manager: SessionManager) -> None:
    session = stata(manager)
    manager.delete(session.id)
    assert not session._thread.is_alive() and manager.list() == []
    with pytest.raises(SessionConflict, match="closed"):
        session.control(PlayControl())

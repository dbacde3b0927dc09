"""ViewerSink: throttled rendering from another thread, GUI state, events, callbacks."""

import threading
import time

import pytest

from app.session.scene import SceneUpdate
from frontend import ViewerCallbacks, ViewerSink, start_viewer
from frontend.history import HistoryRow
from tests.frontend.conftest import free_port, local_maps, said, state


def _wait(predicate, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


@pytest.fixture()
def sink(server):
    sink = ViewerSink(server, max_rate_hz=5.0)
    yield sink
    sink.close()


def test_publishing_from_a_worker_is_throttled_and_ends_on_the_newest(sink, early, later):
    def worker():
        for k in range(30):
            result = early if k < 29 else later
            sink.publish(
                SceneUpdate("tour", result.snapshot, None, tuple([]), local_maps=local_maps(result))
            )
            time.sleep(0.01)

    thread = threading.Thread(target=worker)
    started = time.monotonic()
    thread.start()
    thread.join()
    assert _wait(lambda: sink.scene.registry()["nodes"] == len(later.snapshot.top.nodes))
    elapsed = time.monotonic() - started
    assert sink.renders <= 5.0 * elapsed + 2  # at most max_rate_hz, not 30


def test_baseline_switch_and_particle_choice(sink, early, later):
    sink.publish(
        SceneUpdate("tour", later.snapshot, early.snapshot, tuple([]), local_maps=local_maps(later))
    )
    sink.render_now()
    assert sink.scene.registry()["nodes"] == len(later.snapshot.top.nodes)
    sink._set_run("baseline")
    sink.render_now()
    assert sink.scene.registry()["nodes"] == len(early.snapshot.top.nodes)
    sink._set_run("semantic")
    sink._set_particle(2)
    sink.render_now()
    assert sink.scene.particle.index == 2


def test_history_keeps_one_row_per_utterance(sink, later):
    received = said(1, "received", None)
    queued = said(2, "queued", 7)
    grounded = said(5, "grounded", 12, detail="in 3 of 3")
    sink.publish(SceneUpdate("tour", later.snapshot, None, (received,)))
    sink.publish(SceneUpdate("tour", later.snapshot, None, (received, queued)))
    sink.publish(SceneUpdate("tour", later.snapshot, None, (grounded,)))
    assert sink.sessions["tour"].history.rows == [
        HistoryRow("The lab is down the hall", "grounded", 7, "in 3 of 3")
    ]
    sink.render_now()
    assert "grounded" in sink.guide.history.content and "in 3 of 3" in sink.guide.history.content
    sink.publish(SceneUpdate("tour", later.snapshot, None, (state(9, reset=True),)))
    assert sink.sessions["tour"].history.rows == []
    sink.render_now()
    assert "Nothing said yet" in sink.guide.history.content


def test_route_to_a_label(sink, later):
    sink.publish(SceneUpdate("tour", later.snapshot, None, tuple([]), local_maps=local_maps(later)))
    sink._set_route("gym")
    sink.render_now()
    top = later.snapshot.top
    assert sink.scene.route_nodes[0] == top.nodes[-1].id
    goal = max((n.labels["gym"], n.id) for n in top.nodes if n.informative)[1]
    assert sink.scene.route_nodes[-1] == goal
    assert "m</b> to “gym”" in sink.review.route_result.content


def test_callbacks_reach_the_owner_and_programmatic_values_do_not(server, later):
    heard, seeks = [], []
    callbacks = ViewerCallbacks(on_utterance=heard.append, on_seek=seeks.append)
    sink = ViewerSink(server, callbacks)
    try:
        sink.guide.text.value = "  this is the gym  "
        sink.guide._send()
        assert heard == ["this is the gym"] and sink.guide.text.value == ""
        sink.show_replay(0.4, playing=True)
        assert sink.replay.seek.value == pytest.approx(0.4) and seeks == []
    finally:
        sink.close()


def test_sessions_are_listed_and_chosen(sink, early, later):
    sink.publish(SceneUpdate("a", early.snapshot, None, tuple([])))
    sink.publish(SceneUpdate("b", later.snapshot, None, tuple([])))
    sink.render_now()
    assert sink.picker.dropdown.options == ("a", "b") and sink.current == "a"
    sink.show_session("b")
    sink.render_now()
    assert sink.scene.registry()["nodes"] == len(later.snapshot.top.nodes)


def test_start_viewer_serves_on_the_port():
    port = free_port()
    sink = start_viewer(port, host="127.0.0.1")
    try:
        assert isinstance(sink, ViewerSink) and sink.server.get_port() == port
    finally:
        sink.close()
        sink.server.stop()


def test_publish_takes_progress(sink, later):
    sink.publish(SceneUpdate("tour", later.snapshot, None, tuple([]), progress=0.25, playing=False))
    assert sink.replay.seek.value == pytest.approx(0.25)
    assert "paused" in sink.replay.status.content

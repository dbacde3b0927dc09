"""ViewerSink: one view per browser, throttled rendering, the guide's loop, stale state."""

import threading
import time

import pytest

from app.session.scene import SceneUpdate
from core.errors import SemanticMapsError
from frontend import ViewerCallbacks, ViewerSink, start_viewer
from frontend.callbacks import MAX_UTTERANCE_CHARS
from frontend.frame import NO_BASELINE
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
def other_server():
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield server
    server.stop()


def make_sink(server, callbacks=None, **kwargs):
    return ViewerSink(server, callbacks, max_rate_hz=5.0, **kwargs)


@pytest.fixture()
def sink(server):
    sink = make_sink(server)
    yield sink
    sink.close()


def view_on(sink, server, key=1):
    """A browser's view drawn into ``server``'s own gui and scene."""
    return sink.add_view(key, server.gui, server.scene)


def test_publishing_from_a_worker_is_throttled_and_ends_on_the_newest(sink, server, early, later):
    view = view_on(sink, server)

    def worker():
        for k in range(30):
            result = early if k < 29 else later
            sink.publish(
                SceneUpdate("tour", result.snapshot, None, (), local_maps=local_maps(result))
            )
            time.sleep(0.01)

    thread = threading.Thread(target=worker)
    started = time.monotonic()
    thread.start()
    thread.join()
    assert _wait(lambda: view.scene.registry()["nodes"] == len(later.snapshot.top.nodes))
    elapsed = time.monotonic() - started
    assert view.renders <= 5.0 * elapsed + 2  # at most max_rate_hz, not 30


def test_two_browsers_hold_their_own_run_and_particle(sink, server, other_server, early, later):
    a, b = view_on(sink, server, 1), view_on(sink, other_server, 2)
    sink.publish(
        SceneUpdate("tour", later.snapshot, early.snapshot, (), local_maps=local_maps(later))
    )
    a._set(run="baseline")
    b._set(particle=2)
    sink.render_now()
    assert a.scene.registry()["nodes"] == len(early.snapshot.top.nodes)
    assert a.scene.particle.index == early.snapshot.top_particle
    assert b.scene.registry()["nodes"] == len(later.snapshot.top.nodes)
    assert b.scene.particle.index == 2
    assert (a.choices.run, a.choices.particle) == ("baseline", None)
    assert (b.choices.run, b.choices.particle) == ("semantic", 2)


def test_words_show_at_once_then_turn_into_their_outcome(server, later):
    heard = []
    sink = make_sink(
        server, ViewerCallbacks(on_utterance=lambda sid, text: heard.append((sid, text)))
    )
    try:
        view = view_on(sink, server)
        sink.publish(SceneUpdate("tour", later.snapshot, None, ()))
        sink.render_now()
        view.guide.text.value = "  The lab is down the hall  "
        view.guide._send()
        assert heard == [("tour", "The lab is down the hall")] and view.guide.text.value == ""
        sink.render_now()  # before the session said anything: the browser's own row
        assert "“The lab is down the hall”" in view.guide.history.content
        assert "received" in view.guide.history.content
        sink.publish(SceneUpdate("tour", later.snapshot, None, (said(1, "received", None),)))
        sink.publish(SceneUpdate("tour", later.snapshot, None, (said(2, "queued", 7),)))
        sink.publish(
            SceneUpdate(
                "tour", later.snapshot, None, (said(5, "grounded", 12, detail="in 3 of 3"),)
            )
        )
        sink.render_now()
        assert view.frame(sink.sessions, ("tour",)).history == (
            HistoryRow("The lab is down the hall", "grounded", 7, "in 3 of 3"),
        )
        assert "grounded" in view.guide.history.content
        sink.publish(SceneUpdate("tour", later.snapshot, None, (state(9, reset=True),)))
        sink.render_now()
        assert "Nothing said yet" in view.guide.history.content
    finally:
        sink.close()


def test_refusals_are_shown_and_overlong_words_never_leave(server, later):
    heard = []

    def refuse(session_id: str, text: str) -> None:
        heard.append(text)
        raise SemanticMapsError("the tour has finished: words are no longer placed on the map")

    sink = make_sink(server, ViewerCallbacks(on_utterance=refuse))
    try:
        view = view_on(sink, server)
        sink.publish(SceneUpdate("tour", later.snapshot, None, ()))
        sink.render_now()
        view.guide.text.value = "x" * (MAX_UTTERANCE_CHARS + 1)
        view.guide._send()
        assert heard == []
        view.guide.text.value = "this is the gym"
        view.guide._send()
        assert heard == ["this is the gym"]
        sink.render_now()
        content = view.guide.history.content
        assert content.count("refused") == 2
        assert f"too long: {MAX_UTTERANCE_CHARS + 1} characters" in content
        assert "the tour has finished" in content
    finally:
        sink.close()


def test_route_to_a_label_is_the_cores_and_case_blind(sink, server, later):
    view = view_on(sink, server)
    sink.publish(SceneUpdate("tour", later.snapshot, None, (), local_maps=local_maps(later)))
    view._set(route="GYM")
    sink.render_now()
    top = later.snapshot.top
    assert view.scene.route_nodes[0] == top.nodes[-1].id
    goal = max((n.labels["gym"], n.id) for n in top.nodes if n.informative)[1]
    assert view.scene.route_nodes[-1] == goal
    assert "m</b> to “GYM”" in view.review.route_result.content


def test_a_session_switch_resets_legend_inspector_and_route(sink, server, early, later):
    view = view_on(sink, server)
    sink.publish(SceneUpdate("a", later.snapshot, None, (), local_maps=local_maps(later)))
    sink.publish(SceneUpdate("b", early.snapshot, None, (), local_maps=local_maps(early)))
    sink.render_now()
    assert view.picker.dropdown.options == ("a", "b") and view.choices.session == "a"
    view.scene.select(len(later.snapshot.top.nodes) - 1)
    sink.render_now()
    assert "of particle" in view.review.inspector.content
    later_labels = {label for label, _ in view.legend.shown}
    view._set(session="b")
    sink.render_now()
    assert view.scene.registry()["nodes"] == len(early.snapshot.top.nodes)
    assert view.scene.selected is None and "no node selected" in view.review.inspector.content
    assert {label for label, _ in view.legend.shown} == set(early.snapshot.vocabulary)
    assert set(early.snapshot.vocabulary) < later_labels


def test_deleted_sessions_leave_the_picker(server, early, later):
    live = ["a", "b"]
    sink = make_sink(server, ViewerCallbacks(live_sessions=lambda: list(live)))
    try:
        view = view_on(sink, server)
        sink.publish(SceneUpdate("a", early.snapshot, None, ()))
        sink.publish(SceneUpdate("b", later.snapshot, None, ()))
        sink.render_now()
        assert view.picker.dropdown.options == ("a", "b")
        live.remove("a")
        sink.render_now()
        assert view.picker.dropdown.options == ("b",) and view.choices.session == "b"
        assert "a" not in sink.sessions
    finally:
        sink.close()


def test_the_baseline_of_a_session_without_one_says_so(sink, server, later):
    view = view_on(sink, server)
    sink.publish(SceneUpdate("api", later.snapshot, None, ()))
    view._set(run="baseline")
    sink.render_now()
    assert NO_BASELINE in view.review.note.content
    view._set(run="semantic")
    sink.render_now()
    assert view.review.note.content == ""


def test_the_readout_says_finished_with_time_and_percent(sink, server, later):
    view = view_on(sink, server)
    finished = state(3, reset=False)
    finished = finished.model_copy(
        update={"status": finished.status.model_copy(update={"state": "finished", "t": 10.0})}
    )
    sink.publish(SceneUpdate("tour", later.snapshot, None, (finished,)))
    sink.render_now()
    assert view.replay.status.content.startswith("■ finished · 0:10.0 of 0:10.0 (100 %)")
    halfway = state(4, reset=False)
    halfway = halfway.model_copy(
        update={"status": halfway.status.model_copy(update={"state": "paused", "t": 2.5})}
    )
    sink.publish(SceneUpdate("tour", later.snapshot, None, (halfway,)))
    sink.render_now()
    assert "‖ paused · 0:02.5 of 0:10.0 (25 %)" in view.replay.status.content


def test_start_viewer_serves_on_the_port():
    port = free_port()
    sink = start_viewer(port, host="127.0.0.1")
    try:
        assert isinstance(sink, ViewerSink) and sink.server.get_port() == port
    finally:
        sink.close()
        sink.server.stop()


def test_a_seek_says_so_until_the_tour_re_ran(server, later):
    seeks = []
    sink = make_sink(server, ViewerCallbacks(on_seek=lambda sid, f: seeks.append((sid, f))))
    try:
        view = view_on(sink, server)
        sink.publish(SceneUpdate("tour", later.snapshot, None, (state(1, reset=False),)))
        sink.render_now()
        view._seek(0.4)
        sink.render_now()
        assert seeks == [("tour", 0.4)]
        assert "seeking to 40 %" in view.replay.status.content
        sink.publish(SceneUpdate("tour", later.snapshot, None, (state(2, reset=True),)))
        sink.render_now()
        assert "seeking" not in view.replay.status.content
        assert view.replay.status.content.startswith("▶ playing")
    finally:
        sink.close()


def test_a_refused_control_is_shown_to_its_browser(server, later):
    def refuse(session_id: str) -> None:
        raise SemanticMapsError(f"session {session_id} is live: 'play' does not apply")

    sink = make_sink(server, ViewerCallbacks(on_play=refuse))
    try:
        view = view_on(sink, server)
        sink.publish(SceneUpdate("tour", later.snapshot, None, (state(1, reset=False),)))
        sink.render_now()
        view.replay.controls.on_play()
        sink.render_now()
        assert "refused: session tour is live" in view.replay.status.content
    finally:
        sink.close()

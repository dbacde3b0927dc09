"""The reviewer's workbench in one browser's view: another run beside the map, the places,
exports sent as downloads, layer toggles, the timeline, and events straight from the hub."""

from __future__ import annotations

import time

from app.session.events import EventHub
from app.session.protocol import NodeAddedEvent, UtteranceEvent
from app.session.scene import SceneUpdate
from core.errors import SemanticMapsError
from frontend import ViewerCallbacks, ViewerSink
from frontend.timeline import Timeline, timeline_html
from tests.frontend.conftest import local_maps, said, state


def _wait(predicate, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def _added(seq: int, node: int, t: float, loops: int = 0) -> NodeAddedEvent:
    return NodeAddedEvent(
        session="tour",
        seq=seq,
        node=node,
        t=t,
        T_odom_node=(0.0, 0.0, 0.0),
        points=10,
        latency_ms=1.0,
        loop_closures=loops,
        resampled=False,
    )


def test_the_baseline_is_drawn_beside_the_map_and_both_are_framed(server, early, later):
    sink = ViewerSink(server, ViewerCallbacks())
    try:
        view = sink.add_view(1, server.gui, server.scene)
        update = SceneUpdate("tour", later.snapshot, early.snapshot, (), local_maps(later))
        sink.publish(update)
        sink.render_now()
        side = view.side
        assert side is not None and not side.shown
        assert side.bench.beside.options == ("none", "baseline")  # the runs it has
        view._set(beside="baseline")
        sink.render_now()
        assert side.shown and side.twin.origin.visible
        main, twin = view.scene.extent(), side.twin.extent()
        assert twin[0] >= main[2]  # right of the first map, not over it
        assert side.twin.registry()["nodes"] == len(early.snapshot.top.nodes)
        assert view.scene.title.text == "semantic" and side.twin.title.text == "baseline"
        assert view.scene._framed_extent[2] >= twin[2] - 1e-6  # one view frames both
        view._show_layer("pies", False)
        view._show_layer("ellipses", False)
        assert not side.twin.layers["pies"].visible and not view.scene.layers["pies"].visible
        assert all(
            not item.ellipse.visible
            for item in view.scene.nodes.items.values()
            if item.ellipse is not None
        )
        view._set(beside="")
        sink.render_now()
        assert not side.shown and not side.twin.origin.visible
    finally:
        sink.close()


def test_places_focus_the_camera_and_exports_are_downloaded(server, later):
    asked, files = [], []

    def export(session, kind, run):
        asked.append((session, kind, run))
        if kind == "g2o":
            raise SemanticMapsError("this session has no baseline run")
        return [(f"{session}_{kind}.txt", b"x" * 10)]

    sink = ViewerSink(server, ViewerCallbacks(on_export=export))
    try:
        view = sink.add_view(
            1, server.gui, server.scene, download=lambda n, c: files.append((n, c))
        )
        sink.publish(SceneUpdate("tour", later.snapshot, None, (), local_maps(later)))
        sink.render_now()
        bench = view.side.bench
        assert bench.where and set(bench.places.options) == set(bench.where)
        view.side._export("regions")
        assert asked == [("tour", "regions", "semantic")] and files == [
            ("tour_regions.txt", b"x" * 10)
        ]
        assert "sent tour_regions.txt" in bench.status.content
        view.side._export("g2o")
        assert "no baseline run" in bench.status.content and len(files) == 1
    finally:
        sink.close()


def test_the_timeline_marks_words_and_loop_closures():
    timeline = Timeline()
    timeline.add([_added(1, 0, 1.0), _added(2, 1, 5.0, loops=2), said(3, "received", None)])
    timeline.add([_added(2, 1, 5.0, loops=2)])  # resent: counted once
    assert timeline.loops == [(5.0, 1, 2)] and timeline.said == [
        (1.0, said(3, "received", None).text)
    ]
    assert timeline.node_at(4.0) == 0 and timeline.node_at(6.0) == 1
    strip = timeline_html(timeline, (0.0, 10.0), 5.0, 2)
    assert "<svg" in strip and "2 loop closures" in strip and "1 said" in strip
    assert "node 1, 0:05.0: 2 loop closures" in strip  # the mark's hover title
    timeline.add([state(9, reset=True)])
    assert timeline.nodes == [] and timeline.loops == []


def test_an_outcome_shows_without_a_snapshot(server, later):
    """A paused replay publishes no snapshot: the outcome comes from the event hub."""
    hub = EventHub("tour")
    sink = ViewerSink(server, ViewerCallbacks(events_of=lambda _sid: hub))
    try:
        view = sink.add_view(1, server.gui, server.scene)
        sink.publish(SceneUpdate("tour", later.snapshot, None, ()))
        assert _wait(lambda: "tour" in sink.feed.following())
        hub.publish(
            hub.make(UtteranceEvent, node=None, t=2.0, text="this is the gym", status="received")
        )
        hub.publish(
            hub.make(UtteranceEvent, node=4, t=None, text="this is the gym", status="labelled")
        )
        assert _wait(lambda: "labelled" in (sink.render_now() or view.guide.history.content))
        assert "“this is the gym”" in view.guide.history.content
        hub.publish(None)  # the session was deleted: the feed lets go
        assert _wait(lambda: "tour" not in sink.feed.following())
    finally:
        sink.close()


def test_a_seek_shows_its_progress_and_ends_on_the_hubs_reset(server, later):
    from frontend.replay_panel import readout

    info = state(1, reset=False).status  # 40 of 100 messages, t 1.0 of 0..10 s
    assert readout(info, 0.8).endswith("at 10 %, 12 nodes")
    hub = EventHub("tour")
    sink = ViewerSink(server, ViewerCallbacks(events_of=lambda _sid: hub))
    try:
        view = sink.add_view(1, server.gui, server.scene)
        sink.publish(SceneUpdate("tour", later.snapshot, None, (state(1, reset=False),)))
        sink.render_now()
        view.choices.seeking_to = 0.8
        sink.render_now()
        assert "seeking to 80 %" in view.replay.status.content
        assert _wait(lambda: "tour" in sink.feed.following())
        hub.publish(hub.make(type(state(0, True)), status=info, reset=True))  # the seek ended
        assert _wait(lambda: (sink.render_now() or view.choices.seeking_to) is None)
        assert "seeking" not in view.replay.status.content
    finally:
        sink.close()

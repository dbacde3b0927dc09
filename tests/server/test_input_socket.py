"""``/ws/sessions/{id}/input`` and ``/events``: live input maps, bad input is an error event
and the session goes on; the robot-side streamer plays a file into a live session."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.settings import Settings
from tests.server.conftest import receive_until, stata_lines, wait_for_state


def test_live_input_maps_and_reports_utterances(client: TestClient) -> None:
    header, lines = stata_lines(800)
    info = client.post("/api/sessions", json={"header": header}).json()
    assert info["state"] == "live"
    sid = info["id"]
    with (
        client.websocket_connect(f"/ws/sessions/{sid}/events") as events,
        client.websocket_connect(f"/ws/sessions/{sid}/input") as robot,
    ):
        hello = events.receive_json()
        assert hello["type"] == "session_state" and hello["status"]["state"] == "live"
        for line in lines[:400]:
            robot.send_text(line)
        robot.send_text(json.dumps({"type": "utterance", "text": "This is the gym"}))
        for line in lines[400:]:
            robot.send_text(line)
        seen = receive_until(
            events,
            lambda e: (
                e["type"] == "utterance"
                and e["text"] == "This is the gym"
                and e["status"] != "received"
            ),
        )
    kinds = {e["type"] for e in seen}
    assert {"node_added", "edges_added", "labels_changed", "utterance"} <= kinds
    gym = [e for e in seen if e["type"] == "utterance" and e["text"] == "This is the gym"]
    assert [e["status"] for e in gym] == ["received", "labelled"]
    assert gym[1]["clauses"][0]["figure"] == "gym"
    labels = [lab["label"] for e in seen if e["type"] == "labels_changed" for lab in e["labels"]]
    assert "elevator lobby" in labels
    assert all(b["seq"] > a["seq"] for a, b in zip(seen, seen[1:]))
    assert client.get(f"/api/sessions/{sid}").json()["nodes"] >= 5


NAN_ODOMETRY = '{"type":"odometry","t":NaN,"x":0,"y":0,"theta":0}'


@pytest.mark.parametrize(
    "raw, reason",
    [
        ("{not json", "not valid JSON"),
        ('{"type":"teleport","t":1}', "unknown message type 'teleport'"),
        (NAN_ODOMETRY, "NaN is not a valid number"),
        ('{"type":"odometry","t":1,"x":"east","y":0,"theta":0}', "odometry: x:"),
        ('{"type":"scan","t":1,"ranges":[1.0]}', "1 ranges, the header's laser has 360 beams"),
        ('{"type":"scan","t":1,"ranges":[' + ",".join(["1.0"] * 20000) + "]}", "exceeds the limit"),
        ('{"type":"play"}', "is live"),
    ],
)
def test_malformed_input_is_an_error_event_and_the_session_goes_on(
    client: TestClient, raw: str, reason: str
) -> None:
    header, lines = stata_lines(300)
    sid = client.post("/api/sessions", json={"header": header}).json()["id"]
    with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
        for line in lines[:150]:
            robot.send_text(line)
        robot.send_text(raw)
        error = robot.receive_json()
        assert error["type"] == "error" and reason in error["reason"], error
        for line in lines[150:]:
            robot.send_text(line)
        robot.send_text('{"type":"finish"}')
        info = wait_for_state(client, sid, "finished")
    assert info["state"] == "finished" and info["error"] is None
    assert info["message_index"] == 300 and info["nodes"] >= 4


def test_time_going_backwards_is_refused(client: TestClient) -> None:
    header, lines = stata_lines(50)
    sid = client.post("/api/sessions", json={"header": header}).json()["id"]
    with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
        robot.send_text(lines[-1])
        robot.send_text(lines[1])
        assert "is before the previous message" in robot.receive_json()["reason"]


def test_stream_tour_plays_a_file_into_a_live_session(tmp_path: Path, square_tour: Path) -> None:
    import socket
    import threading

    import uvicorn

    from app.clients.streamer import main_stream

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    settings = Settings(particles=3, sessions_dir=tmp_path / "s", port=port)
    app = create_app(settings)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="error"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        while not server.started:
            time.sleep(0.02)
        code, text = main_stream(str(square_tour), f"ws://127.0.0.1:{port}", speed=0)
        assert code == 0, text
        assert text.startswith(
            "streamed 84 messages to ws://127.0.0.1:"
        )  # 41 odometry, 41 scans, 2 utterances
        (session,) = app.state.manager.list()
        for _ in range(200):
            if session.info().state == "finished":
                break
            time.sleep(0.05)
        info = session.info()
        assert (info.kind, info.state, info.message_index) == ("live", "finished", 84)
        assert "gym" in session.published.snapshot.vocabulary
        code, text = main_stream(str(square_tour), "ws://127.0.0.1:1", speed=0)
        assert code == 2 and text.startswith("cannot stream to ws://127.0.0.1:1")
        code, text = main_stream(str(square_tour), f"http://127.0.0.1:{port}/", speed=0)
        assert code == 0 and text.startswith(f"streamed 84 messages to ws://127.0.0.1:{port}/ws/")
        code, text = main_stream(str(square_tour), "ftp://127.0.0.1", speed=0)
        assert code == 2 and "must start with http://, https://, ws:// or wss://" in text
        assert len(app.state.manager.list()) == 2
    finally:
        server.should_exit = True
        thread.join(10)

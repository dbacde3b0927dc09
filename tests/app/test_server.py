"""The REST API and the websockets, through FastAPI's TestClient, on short tour prefixes."""

from __future__ import annotations

import gzip
import itertools
import json
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.server.factory import create_app
from app.settings import Settings
from core.tours.samples import sample_tours_dir

STATA = sample_tours_dir() / "stata_floor1.jsonl.gz"


def stata_lines(count: int) -> tuple[dict, list[str]]:
    """The header and the first ``count`` sensor messages (no ground truth) of stata_floor1."""
    with gzip.open(STATA, "rt") as file:
        header = json.loads(next(file))
        sensor = (
            line for line in file if json.loads(line)["type"] in ("odometry", "scan", "utterance")
        )
        return header, list(itertools.islice(sensor, count))


@pytest.fixture
def client(tmp_path: Path):
    settings = Settings(
        particles=3,
        sessions_dir=tmp_path / "sessions",
        snapshot_interval_s=0,
        max_message_bytes=64_000,
    )
    with TestClient(create_app(settings)) as test_client:
        yield test_client


def test_session_lifecycle(client: TestClient) -> None:
    created = client.post("/api/sessions", json={"tour": "stata_floor1"})
    assert created.status_code == 201, created.text
    info = created.json()
    assert (info["kind"], info["state"], info["nodes"], info["particles"]) == (
        "sample",
        "paused",
        0,
        3,
    )
    assert info["messages_total"] == 8099 and info["t_span"] == [0.0, 269.75]
    assert [s["id"] for s in client.get("/api/sessions").json()] == [info["id"]]
    assert client.get(f"/api/sessions/{info['id']}").json()["tour"] == "stata_floor1"
    assert client.delete(f"/api/sessions/{info['id']}").status_code == 204
    missing = client.get(f"/api/sessions/{info['id']}")
    assert missing.status_code == 404 and info["id"] in missing.json()["detail"]


@pytest.mark.parametrize(
    "name", ["../stata_floor1", "recipes/stata_floor1", "/etc/passwd", "..", "no_such_tour"]
)
def test_tour_names_stay_inside_the_tours_folder(client: TestClient, name: str) -> None:
    response = client.post("/api/sessions", json={"tour": name})
    assert response.status_code == 404
    assert "stata_floor1" in response.json()["detail"]  # the known tours are listed


def test_create_needs_exactly_one_source(client: TestClient) -> None:
    header, _ = stata_lines(0)
    response = client.post("/api/sessions", json={"tour": "stata_floor1", "header": header})
    assert response.status_code == 422
    assert "exactly one of tour" in response.text


def test_replay_control_steps_seeks_and_snapshots(client: TestClient) -> None:
    sid = client.post("/api/sessions", json={"tour": "stata_floor1"}).json()["id"]
    stepped = client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": 4}).json()
    assert (stepped["nodes"], stepped["baseline_nodes"], stepped["state"]) == (4, 4, "paused")
    snapshot = client.get(f"/api/sessions/{sid}/snapshot").json()
    assert set(snapshot) == {
        "node_count",
        "vocabulary",
        "particles",
        "top_particle",
        "topology_groups",
    }
    assert snapshot["node_count"] == 4 and len(snapshot["particles"]) == 3
    assert "elevator lobby" in snapshot["vocabulary"]
    baseline = client.get(f"/api/sessions/{sid}/snapshot", params={"mode": "baseline"}).json()
    assert baseline["node_count"] == 4
    back = client.post(f"/api/sessions/{sid}/replay/seek", params={"node": 1}).json()
    assert back["nodes"] == 2  # node index 1 is the newest in the map
    ahead = client.post(f"/api/sessions/{sid}/replay/seek", params={"t": 20.0}).json()
    assert 20.0 - 1.0 < ahead["t"] <= 20.0
    assert (
        client.post(f"/api/sessions/{sid}/replay/speed", params={"factor": "max"}).json()["speed"]
        == "max"
    )
    assert (
        client.post(f"/api/sessions/{sid}/replay/speed", params={"factor": "fast"}).status_code
        == 422
    )
    assert client.post(f"/api/sessions/{sid}/replay/seek").status_code == 422
    assert client.post(f"/api/sessions/{sid}/replay/play").json()["state"] == "playing"
    assert client.post(f"/api/sessions/{sid}/replay/pause").json()["state"] == "paused"


def test_replay_control_on_a_live_session_is_a_conflict(client: TestClient) -> None:
    header, _ = stata_lines(0)
    sid = client.post("/api/sessions", json={"header": header}).json()["id"]
    response = client.post(f"/api/sessions/{sid}/replay/play")
    assert response.status_code == 409 and "live" in response.json()["detail"]


def receive_until(ws, predicate, limit: int = 2000) -> list[dict]:
    events = []
    for _ in range(limit):
        events.append(ws.receive_json())
        if predicate(events[-1]):
            return events
    raise AssertionError(f"no matching event in {limit}: {events[-5:]}")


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
        for _ in range(100):  # the finish is done once the session reports finished
            if client.get(f"/api/sessions/{sid}").json()["state"] == "finished":
                break
            import time

            time.sleep(0.05)
    info = client.get(f"/api/sessions/{sid}").json()
    assert info["state"] == "finished" and info["error"] is None
    assert info["message_index"] == 300 and info["nodes"] >= 4


def test_time_going_backwards_is_refused(client: TestClient) -> None:
    header, lines = stata_lines(50)
    sid = client.post("/api/sessions", json={"header": header}).json()["id"]
    with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
        robot.send_text(lines[-1])
        robot.send_text(lines[1])
        assert "is before the previous message" in robot.receive_json()["reason"]


@pytest.fixture
def secured(tmp_path: Path):
    settings = Settings(
        particles=3, sessions_dir=tmp_path / "s", guide_token="g-secret", reviewer_token="r-secret"
    )
    with TestClient(create_app(settings)) as test_client:
        yield test_client


def test_tokens_and_roles_over_rest(secured: TestClient) -> None:
    assert secured.get("/api/sessions").status_code == 401
    assert "token is required" in secured.get("/api/sessions").json()["detail"]
    assert secured.get("/api/sessions", params={"token": "wrong"}).status_code == 401
    assert secured.get("/api/sessions", params={"token": "r-secret"}).json() == []
    refused = secured.post(
        "/api/sessions", json={"tour": "stata_floor1"}, headers={"Authorization": "Bearer r-secret"}
    )
    assert refused.status_code == 403 and "guide token" in refused.json()["detail"]
    created = secured.post(
        "/api/sessions", json={"tour": "stata_floor1"}, headers={"Authorization": "Bearer g-secret"}
    )
    assert created.status_code == 201
    sid = created.json()["id"]
    assert secured.post(f"/api/sessions/{sid}/replay/step?token=r-secret").status_code == 403
    assert secured.get(f"/api/sessions/{sid}/snapshot?token=r-secret").status_code == 200


def test_reviewer_cannot_send_input(secured: TestClient) -> None:
    header, lines = stata_lines(1)
    sid = secured.post("/api/sessions?token=g-secret", json={"header": header}).json()["id"]
    with secured.websocket_connect(f"/ws/sessions/{sid}/input?token=r-secret") as ws:
        assert "guide token" in ws.receive_json()["reason"]
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_json()
    assert closed.value.code == 4403
    with secured.websocket_connect(f"/ws/sessions/{sid}/events") as ws:
        ws.receive_json()
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_json()
    assert closed.value.code == 4401
    with secured.websocket_connect(f"/ws/sessions/{sid}/events?token=r-secret") as ws:
        assert ws.receive_json()["type"] == "session_state"
    with secured.websocket_connect(f"/ws/sessions/{sid}/input?token=g-secret") as ws:
        ws.send_text(lines[0])
        ws.send_text("{}")
        assert "unknown message type None" in ws.receive_json()["reason"]


def test_upload_is_validated_before_the_session_starts(
    client: TestClient, square_tour: Path, tmp_path: Path
) -> None:
    good = client.post(
        "/api/sessions/upload", params={"name": "square.jsonl.gz"}, content=square_tour.read_bytes()
    )
    assert good.status_code == 201, good.text
    assert good.json()["kind"] == "upload" and good.json()["messages_total"] == 125
    lines = gzip.open(square_tour, "rt").read().splitlines()
    lines[5] = lines[5].replace('"x":', '"x":"oops","_":', 1) if '"x":' in lines[5] else "{]"
    bad = client.post(
        "/api/sessions/upload",
        params={"name": "bad.jsonl"},
        content=("\n".join(lines) + "\n").encode(),
    )
    assert bad.status_code == 422 and bad.json()["detail"].startswith("bad.jsonl:6: ")
    assert len(client.get("/api/sessions").json()) == 1
    uploads = list((tmp_path / "sessions" / "uploads").iterdir())
    assert len(uploads) == 1  # the refused file is gone
    assert client.post("/api/sessions/upload", content=b"").status_code == 422
    named = client.post("/api/sessions/upload", params={"name": "../x"}, content=b"{}")
    assert named.status_code == 422 and "plain file name" in named.json()["detail"]


def test_upload_size_limit(tmp_path: Path, square_tour: Path) -> None:
    settings = Settings(particles=3, sessions_dir=tmp_path / "s", max_upload_bytes=100)
    with TestClient(create_app(settings)) as small:
        response = small.post("/api/sessions/upload", content=square_tour.read_bytes())
    assert response.status_code == 413 and "100 bytes" in response.json()["detail"]


def test_openapi_documents_the_api(client: TestClient) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    for path in [
        "/api/sessions",
        "/api/sessions/upload",
        "/api/sessions/{session_id}",
        "/api/sessions/{session_id}/replay/seek",
        "/api/sessions/{session_id}/route",
        "/api/sessions/{session_id}/export/graph.g2o",
    ]:
        assert path in paths


def test_stream_tour_plays_a_file_into_a_live_session(tmp_path: Path, square_tour: Path) -> None:
    import socket
    import threading
    import time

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
    finally:
        server.should_exit = True
        thread.join(10)

"""Origins, subprotocol tokens, the bounded create body, the labels-only run, undo over the
API, gap-free event numbers and the background reaper."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.server.factory import create_app
from app.session.manager import SessionManager
from app.session.tour_sources import live_source
from app.settings import Settings
from core.tours.format import TourHeader
from tests.server.conftest import receive_until, stata_lines

EVIL = {"Origin": "http://evil.example"}
HEADER, LINES = stata_lines(300)


def test_a_foreign_origin_is_refused_with_or_without_tokens(
    client: TestClient, secured: TestClient
) -> None:
    for test_client, auth in ((client, {}), (secured, {"Authorization": "Bearer g-secret"})):
        refused = test_client.post("/api/sessions", json={"tour": "x"}, headers={**EVIL, **auth})
        assert refused.status_code == 403 and refused.json()["code"] == "forbidden"
        assert "evil.example" in refused.json()["detail"]
        own = {"Origin": "http://testserver", **auth}  # TestClient's Host is testserver
        assert test_client.post("/api/sessions", json={"tour": "x"}, headers=own).status_code == 404
        assert test_client.get("/api/sessions", headers={**EVIL, **auth}).status_code == 200
        with test_client.websocket_connect("/ws/sessions/x/events", headers={**EVIL, **auth}) as ws:
            assert "evil.example" in ws.receive_json()["reason"]
            with pytest.raises(WebSocketDisconnect) as closed:
                ws.receive_json()
            assert closed.value.code == 4403


def test_the_speech_socket_checks_origin_and_takes_a_subprotocol_token(
    secured: TestClient,
) -> None:
    auth = {"Authorization": "Bearer g-secret"}
    created = secured.post("/api/sessions", json={"header": HEADER}, headers=auth).json()
    path = f"/ws/sessions/{created['id']}/speech"
    with secured.websocket_connect(path, headers={**EVIL, **auth}) as ws:
        assert "evil.example" in ws.receive_json()["reason"]
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_json()
        assert closed.value.code == 4403
    with secured.websocket_connect(
        path, subprotocols=["semantic-maps", "semantic-maps.token.g-secret"]
    ) as ws:
        assert ws.accepted_subprotocol == "semantic-maps"
        ws.send_text(json.dumps({"type": "start"}))
        assert ws.receive_json() == {"type": "listening"}


def test_an_allowed_origin_passes(tmp_path: Path) -> None:
    settings = Settings(particles=1, data_dir=tmp_path, allowed_origins=["http://evil.example"])
    with TestClient(create_app(settings)) as test_client:
        assert (
            test_client.post("/api/sessions", json={"tour": "x"}, headers=EVIL).status_code == 404
        )


def test_a_token_in_a_subprotocol_opens_the_socket(secured: TestClient) -> None:
    auth = {"Authorization": "Bearer g-secret"}
    created = secured.post("/api/sessions", json={"header": HEADER}, headers=auth).json()
    path = f"/ws/sessions/{created['id']}/events"
    with secured.websocket_connect(
        path, subprotocols=["semantic-maps", "semantic-maps.token.r-secret"]
    ) as ws:
        assert ws.accepted_subprotocol == "semantic-maps"  # the token is not echoed
        hello = ws.receive_json()
        assert hello["type"] == "session_state" and hello["seq"] is None
        assert hello["socket_seq"] == 0
    with secured.websocket_connect(path, subprotocols=["semantic-maps.token.wrong"]) as ws:
        assert ws.receive_json()["reason"] == "the token is not valid"


def test_the_create_body_is_bounded_before_it_is_parsed(client: TestClient) -> None:
    big = json.dumps({"tour": "x" * 70_000})  # the fixture's max_message_bytes is 64 kB
    refused = client.post(
        "/api/sessions", content=big, headers={"content-type": "application/json"}
    )
    assert refused.status_code == 413 and refused.json()["code"] == "too_large"
    deep = "[" * 5000 + "]" * 5000
    nested = client.post(
        "/api/sessions", content=deep, headers={"content-type": "application/json"}
    )
    assert nested.status_code == 400 and "nested" in nested.json()["detail"]
    invalid = client.post("/api/sessions", json={"tour": "stata_floor1", "particles": 0})
    assert invalid.status_code == 422 and invalid.json()["errors"][0]["loc"][0] == "body"


def test_a_labels_only_session_and_undo_over_the_api(client: TestClient) -> None:
    body = {"header": HEADER, "mode": "labels", "baseline": True}
    info = client.post("/api/sessions", json=body).json()
    assert info["mode"] == "labels"
    sid = info["id"]
    assert client.post(f"/api/sessions/{sid}/utterances/undo").status_code == 409
    with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
        for k, line in enumerate(LINES):
            robot.send_text(json.dumps({**json.loads(line), "seq": k}))
        robot.send_text(
            json.dumps({"type": "utterance", "text": "This is the kitchen", "seq": 300})
        )
        robot.send_text('{"type": "undo", "seq": 301}')
        replies = receive_until(robot, lambda e: e.get("input_seq") == 301)
    assert [r["socket_seq"] for r in replies] == list(range(len(replies)))
    assert all(r["seq"] is None for r in replies) and replies[-1]["type"] == "ack"
    snapshot = client.get(f"/api/sessions/{sid}/snapshot?mode=labels").json()
    counts = [
        n["label_counts"].get("kitchen", 0) for p in snapshot["particles"] for n in p["nodes"]
    ]
    assert snapshot["node_count"] > 3 and max(counts) == 0
    assert client.get(f"/api/sessions/{sid}/snapshot?mode=baseline").status_code == 200
    assert client.get(f"/api/sessions/{sid}/snapshot?mode=semantic").status_code == 409
    assert client.post(f"/api/sessions/{sid}/utterances/undo").status_code == 200


def test_broadcast_events_are_numbered_without_gaps(client: TestClient) -> None:
    sid = client.post("/api/sessions", json={"header": HEADER}).json()["id"]
    with client.websocket_connect(f"/ws/sessions/{sid}/events") as events:
        assert events.receive_json()["socket_seq"] == 0
        with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
            robot.send_text('{"type": "odometry", "t": 1e308, "x": 0, "y": 0, "theta": 0}')
            for k, line in enumerate(LINES):
                robot.send_text(json.dumps({**json.loads(line), "seq": k}))
            receive_until(robot, lambda e: e.get("input_seq") == len(LINES) - 1)
            robot.send_text('{"type": "finish"}')
            seen = receive_until(events, finished, 5000)
    numbers = [e["seq"] for e in seen]
    assert numbers == list(range(numbers[0], numbers[0] + len(numbers)))


def finished(event: dict) -> bool:
    return event["type"] == "session_state" and event["status"]["state"] == "finished"


def test_the_reaper_removes_idle_sessions_and_their_files(tmp_path: Path) -> None:
    settings = Settings(particles=1, data_dir=tmp_path, idle_ttl_s=0.5, reap_every_s=0.2)
    manager = SessionManager(settings)
    try:
        session = manager.create(live_source(TourHeader.model_validate(HEADER)))
        folder = tmp_path / "sessions" / session.id
        assert folder.is_dir()
        for _ in range(50):
            if not manager.list() and not folder.exists():  # the files go after the worker
                break
            time.sleep(0.1)
        assert manager.list() == [] and not folder.exists()
    finally:
        manager.close()

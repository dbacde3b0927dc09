"""Tokens and roles: REST answers 401/403, refused sockets close with 4401/4403/4404."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from tests.server.conftest import stata_lines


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


def test_the_token_is_checked_before_the_session_is_looked_up(secured: TestClient) -> None:
    assert secured.get("/api/sessions/nope").status_code == 401
    assert secured.post("/api/sessions/nope/replay/play?token=r-secret").status_code == 403
    assert secured.get("/api/sessions/nope/export/graph.g2o?token=r-secret").status_code == 404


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
    with secured.websocket_connect("/ws/sessions/nope/events?token=r-secret") as ws:
        assert "nope" in ws.receive_json()["reason"]
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_json()
    assert closed.value.code == 4404

"""``/api/sessions/{id}/replay/*`` and the snapshot: stepping, seeking, pacing a replay."""

from __future__ import annotations

from fastapi.testclient import TestClient

from tests.server.conftest import stata_lines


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


def test_control_of_a_missing_session_is_not_found(client: TestClient) -> None:
    response = client.post("/api/sessions/nope/replay/step", params={"nodes": 2})
    assert response.status_code == 404 and "nope" in response.json()["detail"]
    assert client.get("/api/sessions/nope/snapshot").status_code == 404

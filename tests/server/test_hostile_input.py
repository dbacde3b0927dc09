"""Every reproducer of the hostile-input report, against the real app: each gets a clear
refusal (an ``error`` event on the input socket, or a 4xx with the one error body) and the
session, its worker and its socket stay alive and map what follows."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from tests.server.conftest import receive_until, rss_mb, stata_lines, wait_for_state

DEEP = "[" * 30_000 + "]" * 30_000  # under the fixture's 64 kB frame limit
LONG_INT = '{"type":"step","nodes":' + "7" * 4301 + "}"


@pytest.mark.parametrize(
    "raw, reason",
    [
        (DEEP, "JSON nested more than 16 levels deep"),
        (LONG_INT, "integer of 4301 digits is out of range"),
        ('{"type":"odometry","t":1e308,"x":0,"y":0,"theta":0}', "odometry: t must be within"),
        ('{"type":"odometry","t":1e6,"x":0,"y":0,"theta":0}', "more than the 3600 s horizon"),
        ('{"type":"odometry","t":20,"x":1e308,"y":0,"theta":0}', "x and y must be within"),
        ('{"type":"utterance","text":"' + "gym " * 600 + '"}', "at most 500 characters"),
        ('{"type":"speed","factor":1e-300}', "a speed is 0 or 'max'"),
        ('{"type":"pause"}', "is live"),
    ],
)
def test_a_hostile_frame_is_refused_and_the_live_session_maps_on(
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
        for line in lines[150:]:  # the clock was not poisoned: these are all taken
            robot.send_text(line)
        robot.send_text('{"type":"finish"}')
        info = wait_for_state(client, sid, "finished")
        robot.send_text('{"type":"pause"}')  # the socket is still open and answering
        assert "is live" in robot.receive_json()["reason"]
    assert info["error"] is None and info["message_index"] == 300 and info["nodes"] >= 4


def test_messages_after_finish_are_refused_with_a_reason(client: TestClient) -> None:
    header, lines = stata_lines(60)
    sid = client.post("/api/sessions", json={"header": header}).json()["id"]
    with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
        for line in lines[:50]:
            robot.send_text(line)
        robot.send_text('{"type":"finish"}')
        robot.send_text(lines[50])
        refused = robot.receive_json()
        assert refused["message_type"] == "odometry" or refused["message_type"] == "scan"
        assert "is finished: input is refused" in refused["reason"]
        robot.send_text('{"type":"utterance","text":"This is the gym"}')
        assert "is finished" in robot.receive_json()["reason"]
    assert wait_for_state(client, sid, "finished")["message_index"] == 50


def test_a_refusal_by_the_worker_reaches_the_sender(client: TestClient, square_tour: Path) -> None:
    upload = client.post("/api/sessions/upload", content=square_tour.read_bytes())
    sid = upload.json()["id"]
    client.post(f"/api/sessions/{sid}/replay/speed", params={"factor": "max"})
    client.post(f"/api/sessions/{sid}/replay/play")
    wait_for_state(client, sid, "finished")
    with (
        client.websocket_connect(f"/ws/sessions/{sid}/events") as events,
        client.websocket_connect(f"/ws/sessions/{sid}/input") as guide,
    ):
        events.receive_json()  # the session_state greeting
        guide.send_text('{"type":"utterance","text":"This is the gym"}')
        refused = guide.receive_json()  # refused on the worker, not by the socket
        assert refused["type"] == "error" and "is finished" in refused["reason"]
        assert refused["message_type"] == "utterance"
        seen = receive_until(events, lambda e: e["type"] == "error")
        assert "is finished" in seen[-1]["reason"]


def test_replay_speed_out_of_range_is_a_422_and_the_worker_lives(client: TestClient) -> None:
    sid = client.post("/api/sessions", json={"tour": "stata_floor1"}).json()["id"]
    for factor in ("1e-300", "1e300", "-1", "nan", "inf"):
        response = client.post(f"/api/sessions/{sid}/replay/speed", params={"factor": factor})
        assert response.status_code == 422, (factor, response.text)
        assert response.json()["code"] == "invalid" and "speed" in response.json()["detail"]
    playing = client.post(f"/api/sessions/{sid}/replay/play").json()
    assert playing["state"] == "playing" and playing["speed"] == 1.0
    stepped = client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": 2}).json()
    assert stepped["state"] == "paused" and stepped["nodes"] >= 2 and stepped["error"] is None


def test_a_header_of_fifty_million_beams_is_refused_before_any_engine(
    client: TestClient,
) -> None:
    header, _ = stata_lines(0)
    before = rss_mb()
    huge = {**header, "laser": {**header["laser"], "beam_count": 50_000_000}}
    response = client.post("/api/sessions", json={"header": huge})
    assert response.status_code == 422
    assert response.json() == {
        "code": "invalid",
        "detail": "header.laser: beam_count 50000000 exceeds 8192",
    }
    assert client.get("/api/sessions").json() == []
    assert rss_mb() - before < 100


def test_typed_utterances_take_the_robots_latest_time(client: TestClient) -> None:
    header, lines = stata_lines(400)
    sid = client.post("/api/sessions", json={"header": header}).json()["id"]
    said = []
    with (
        client.websocket_connect(f"/ws/sessions/{sid}/events") as events,
        client.websocket_connect(f"/ws/sessions/{sid}/input") as robot,
        client.websocket_connect(f"/ws/sessions/{sid}/input") as guide,
    ):
        events.receive_json()
        for k, line in enumerate(lines):
            robot.send_text(line)
            if k % 40 == 20:  # the guide types while the robot streams
                guide.send_text(json.dumps({"type": "utterance", "text": f"This is room {k}"}))
                said.append((f"This is room {k}", json.loads(line)["t"]))
        guide.send_text("{oops")  # the first thing the guide hears back is this refusal
        assert "not valid JSON" in guide.receive_json()["reason"]
        received = [
            e
            for e in receive_until(
                events, lambda e: e.get("text") == said[-1][0] and e["status"] == "received"
            )
            if e["type"] == "utterance"
            and e["status"] == "received"
            and e["text"].startswith("This is room")
        ]
    # every utterance is taken (none refused as "before" the robot) and stamped with a time
    # the robot sent, in order. Not "no later than the robot line sent just before it": the
    # robot's and the guide's sockets are two streams, and the server may read robot lines
    # sent after the utterance first (it then stamps the latest robot time it has, as meant)
    robot_t = {json.loads(line)["t"] for line in lines}
    assert [e["text"] for e in received] == [text for text, _ in said]
    assert all(e["t"] in robot_t for e in received)
    assert all(a["t"] <= b["t"] for a, b in zip(received, received[1:]))


def test_after_a_seek_an_utterance_is_heard_at_the_new_place(client: TestClient) -> None:
    sid = client.post("/api/sessions", json={"tour": "stata_floor1"}).json()["id"]
    client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": 8})
    back = client.post(f"/api/sessions/{sid}/replay/seek", params={"node": 1}).json()
    assert back["nodes"] == 2
    with (
        client.websocket_connect(f"/ws/sessions/{sid}/events") as events,
        client.websocket_connect(f"/ws/sessions/{sid}/input") as guide,
    ):
        events.receive_json()
        guide.send_text('{"type":"utterance","text":"This is the kitchen"}')
        heard = receive_until(events, lambda e: e.get("text") == "This is the kitchen")[-1]
        assert heard["t"] == back["t"]  # not the end of the tour the first run reached
        client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": 1})
        done = receive_until(
            events, lambda e: e.get("text") == "This is the kitchen" and e["node"] is not None
        )[-1]
    assert (done["status"], done["node"]) == ("labelled", 2)

"""``/guide`` and ``/ws/sessions/{id}/speech`` in a real app: synthesized PCM streamed as
binary frames becomes a transcript at once, then (applied) a labelled utterance event."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.session.journal import JOURNAL_NAME, read_records
from app.settings import Settings
from core.speech.synthesis import speak
from tests.server.conftest import receive_until, stata_lines
from tests.speech.conftest import needs_synthesis

FRAME_BYTES = 3200  # 100 ms of 16 kHz 16-bit mono


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    folder = tmp_path_factory.mktemp("speech")
    settings = Settings(particles=3, sessions_dir=folder / "sessions", snapshot_interval_s=0)
    with TestClient(create_app(settings)) as test_client:
        yield test_client


def _live_session(client: TestClient) -> tuple[str, list[str]]:
    header, lines = stata_lines(800)
    info = client.post("/api/sessions", json={"header": header}).json()
    return info["id"], lines


def _say(ws, pcm: bytes, auto_apply_above: float | None = None) -> dict:
    ws.send_text(json.dumps({"type": "start", "auto_apply_above": auto_apply_above}))
    assert ws.receive_json() == {"type": "listening"}
    for start in range(0, len(pcm), FRAME_BYTES):
        ws.send_bytes(pcm[start : start + FRAME_BYTES])
    ws.send_text(json.dumps({"type": "stop"}))
    return ws.receive_json()


def test_the_guide_page_and_its_scripts_are_served(client: TestClient) -> None:
    page = client.get("/guide")
    assert page.status_code == 200 and "Hold to talk" in page.text
    assert "--ssl-certfile" in page.text
    script = client.get("/guide/capture.js")
    assert script.status_code == 200 and "registerProcessor" in script.text
    assert client.get("/guide/guide.js").headers["content-type"].startswith("text/javascript")
    assert client.get("/guide/secrets.txt").status_code == 404


@needs_synthesis
def test_speech_is_transcribed_then_applied_and_labelled(client: TestClient) -> None:
    sid, lines = _live_session(client)
    pcm = speak("welcome everyone to the loading dock", "en-us+f3", 180)
    with (
        client.websocket_connect(f"/ws/sessions/{sid}/events") as events,
        client.websocket_connect(f"/ws/sessions/{sid}/input") as robot,
        client.websocket_connect(f"/ws/sessions/{sid}/speech") as speech,
    ):
        events.receive_json()  # session_state
        for line in lines[:400]:
            robot.send_text(line)
        transcript = _say(speech, pcm)
        assert transcript["type"] == "transcript" and transcript["applied"] is False
        assert transcript["alternatives"][0]["text"] == "welcome everyone to the loading dock"
        assert transcript["choice"]["parse"]["clauses"][0]["figure"] == "loading dock"
        speech.send_text(json.dumps({"type": "apply"}))
        assert speech.receive_json() == {
            "type": "applied",
            "text": "welcome everyone to the loading dock",
        }
        for line in lines[400:]:
            robot.send_text(line)
        said = "welcome everyone to the loading dock"
        seen = receive_until(
            events,
            lambda e: e["type"] == "utterance" and e["text"] == said and e["status"] != "received",
        )
    heard = [e for e in seen if e["type"] == "utterance" and e["text"] == said]
    assert [e["status"] for e in heard] == ["received", "labelled"]
    assert heard[-1]["clauses"][0]["figure"] == "loading dock"


@needs_synthesis
def test_auto_apply_above_a_confidence(client: TestClient) -> None:
    sid, _ = _live_session(client)
    pcm = speak("this is the copy room", "en-us", 150)
    with client.websocket_connect(f"/ws/sessions/{sid}/speech") as speech:
        transcript = _say(speech, pcm, auto_apply_above=0.5)
        assert transcript["applied"] is True
        assert transcript["choice"]["alternative"]["text"] == "this is the copy room"
        never = _say(speech, pcm, auto_apply_above=1.0)
        assert never["applied"] is False


@pytest.mark.parametrize(
    ("send", "reason"),
    [
        (lambda ws: ws.send_bytes(b"\x00\x00"), "audio before 'start'"),
        (lambda ws: ws.send_text('{"type": "stop"}'), "'stop' without 'start'"),
        (lambda ws: ws.send_text("{nope"), "not JSON"),
        (lambda ws: ws.send_text('{"type": "shout"}'), "unknown message type 'shout'"),
        (lambda ws: ws.send_text('{"type": "apply"}'), "nothing to apply"),
        (
            lambda ws: ws.send_text('{"type": "start", "auto_apply_above": 7}'),
            "auto_apply_above must be a number in [0, 1]",
        ),
    ],
)
def test_bad_messages_are_errors_and_the_socket_stays_open(
    client: TestClient, send, reason: str
) -> None:
    sid, _ = _live_session(client)
    with client.websocket_connect(f"/ws/sessions/{sid}/speech") as speech:
        send(speech)
        error = speech.receive_json()
        assert error["type"] == "error" and reason in error["reason"]
        speech.send_text('{"type": "cancel"}')
        assert speech.receive_json() == {"type": "cancelled"}


def test_half_a_sample_ends_the_utterance_with_an_error(client: TestClient) -> None:
    sid, _ = _live_session(client)
    with client.websocket_connect(f"/ws/sessions/{sid}/speech") as speech:
        speech.send_text('{"type": "start"}')
        assert speech.receive_json()["type"] == "listening"
        speech.send_bytes(b"\x00\x01\x02")
        assert "whole number of 16-bit samples" in speech.receive_json()["reason"]
        speech.send_text('{"type": "start"}')  # the recognizer was released
        assert speech.receive_json()["type"] == "listening"


def test_unknown_session_is_refused(client: TestClient, tmp_path: Path) -> None:
    with client.websocket_connect("/ws/sessions/nope/speech") as speech:
        assert speech.receive_json()["type"] == "error"


def _spoken_records(client: TestClient, sid: str) -> list[dict]:
    journal = client.app.state.settings.data_folder() / "sessions" / sid / JOURNAL_NAME
    records, _ = read_records(journal)
    return [
        r["message"]
        for r in records
        if r.get("kind") == "feed" and r["message"].get("source") == "speech"
    ]


@needs_synthesis
def test_the_n_best_is_journaled_with_the_engines_choice(client: TestClient) -> None:
    sid, _ = _live_session(client)
    pcm = speak("this is the copy room", "en-us", 150)
    with client.websocket_connect(f"/ws/sessions/{sid}/speech") as speech:
        transcript = _say(speech, pcm, auto_apply_above=0.5)
        assert transcript["applied"] is True
    [said] = _wait_for_spoken(client, sid, 1)
    heard = [a["text"] for a in transcript["alternatives"]]
    assert [a["text"] for a in said["alternatives"]] == heard
    assert said["chosen"] == transcript["choice"]["index"]
    assert said["text"] == heard[said["chosen"]] == "this is the copy room"
    assert said["confidence"] == transcript["choice"]["alternative"]["confidence"]


@needs_synthesis
def test_a_correction_is_acted_on_and_what_was_heard_kept(client: TestClient) -> None:
    sid, _ = _live_session(client)
    pcm = speak("this is the copy room", "en-us", 150)
    with client.websocket_connect(f"/ws/sessions/{sid}/speech") as speech:
        transcript = _say(speech, pcm)
        speech.send_text(json.dumps({"type": "apply", "text": "this is the copier bay"}))
        assert speech.receive_json()["type"] == "applied"
    [said] = _wait_for_spoken(client, sid, 1)
    assert (said["text"], said["chosen"], said["confidence"]) == ("this is the copier bay", 0, 1.0)
    assert said["alternatives"][0]["model"] == "typed"
    heard = [a["text"] for a in transcript["alternatives"]]
    assert [a["text"] for a in said["alternatives"][1:]] == heard


def _wait_for_spoken(client: TestClient, sid: str, count: int, timeout_s: float = 20.0) -> list:
    deadline = time.monotonic() + timeout_s
    while len(spoken := _spoken_records(client, sid)) < count:
        assert time.monotonic() < deadline, "the spoken utterance was never journaled"
        time.sleep(0.05)
    return spoken

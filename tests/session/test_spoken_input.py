"""Transcribed utterances with their n-best: validated, the engine's choice recorded, and
journaled through a real app's input socket."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.session.decoding import parse_input
from app.session.journal import JOURNAL_NAME, read_records
from app.session.protocol import ProtocolError, UtteranceInput
from app.settings import Settings
from core.tours.format import UtteranceMessage
from tests.server.conftest import receive_until, stata_lines

HEARD = [  # the decoder's first path is not what the parser understands
    {"text": "is this the copy room", "confidence": 0.55, "model": "domain"},
    {"text": "this is the copy room", "confidence": 0.3, "model": "domain"},
    {"text": "this is the coffee", "confidence": 0.15, "model": "general"},
]


def _spoken(**fields: object) -> str:
    return json.dumps({"type": "utterance", "source": "speech", "alternatives": HEARD, **fields})


def test_the_most_confident_understood_alternative_is_chosen_and_recorded() -> None:
    message = parse_input(_spoken(text="is this the copy room", t=4.0), 10_000)
    assert isinstance(message, UtteranceMessage)
    assert (message.text, message.chosen, message.confidence) == ("this is the copy room", 1, 0.3)
    assert [a.text for a in message.alternatives] == [a["text"] for a in HEARD]


def test_the_guides_correction_wins_over_what_was_heard() -> None:
    corrected = [{"text": "this is the copier bay", "confidence": 1.0, "model": "typed"}, *HEARD]
    raw = json.dumps(
        {"type": "utterance", "source": "speech", "text": "x", "alternatives": corrected}
    )
    waiting = parse_input(raw, 10_000)
    assert isinstance(waiting, UtteranceInput)  # no t: stamped when applied
    stamped = waiting.stamped(9.5)
    assert (stamped.t, stamped.text, stamped.chosen) == (9.5, "this is the copier bay", 0)


def test_nothing_understood_takes_the_first() -> None:
    heard = [{"text": "hmm", "confidence": 0.2}, {"text": "um yes", "confidence": 0.7}]
    message = UtteranceInput(text="hmm", source="speech", alternatives=heard).stamped(1.0)
    assert (message.text, message.chosen, message.confidence) == ("hmm", 0, 0.2)


@pytest.mark.parametrize(
    ("fields", "reason"),
    [
        ({"source": "typed"}, "need source 'speech'"),
        ({"alternatives": [], "confidence": 0.5, "source": "typed"}, "need source 'speech'"),
        ({"alternatives": [{"text": "a", "confidence": 0.1}] * 21}, "at most 20"),
        ({"alternatives": [{"text": "a" * 501, "confidence": 0.1}]}, "at most 500"),
        ({"alternatives": [{"text": "a", "confidence": 1.5}]}, "less than or equal to 1"),
        ({"alternatives": [{"text": "a", "confidence": 0.1, "model": "gpt"}]}, "'domain'"),
        ({"chosen": 0}, "chosen"),  # the engine chooses, not the sender
    ],
)
def test_bad_speech_fields_are_refused_with_the_reason(fields: dict, reason: str) -> None:
    with pytest.raises(ProtocolError, match=reason):
        parse_input(_spoken(text="this is the lab", **fields), 100_000)


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    folder = tmp_path_factory.mktemp("spoken")
    settings = Settings(particles=3, sessions_dir=folder / "sessions", snapshot_interval_s=0)
    with TestClient(create_app(settings)) as test_client:
        yield test_client


def test_a_live_session_journals_the_choice_and_reports_it(client: TestClient) -> None:
    header, lines = stata_lines(800)
    sid = client.post("/api/sessions", json={"header": header}).json()["id"]
    with (
        client.websocket_connect(f"/ws/sessions/{sid}/events") as events,
        client.websocket_connect(f"/ws/sessions/{sid}/input") as robot,
    ):
        events.receive_json()  # session_state
        for line in lines[:400]:
            robot.send_text(line)
        robot.send_text(_spoken(text="is this the copy room"))
        for line in lines[400:]:
            robot.send_text(line)
        said = "this is the copy room"
        seen = receive_until(
            events,
            lambda e: e["type"] == "utterance" and e["text"] == said and e["status"] != "received",
        )
    heard = [e for e in seen if e["type"] == "utterance" and e["text"] == said]
    assert [e["status"] for e in heard] == ["received", "labelled"]
    assert heard[-1]["clauses"][0]["figure"] == "copy room"
    journal = client.app.state.settings.data_folder() / "sessions" / sid / JOURNAL_NAME
    records, _ = read_records(journal)
    spoken = [
        r["message"]
        for r in records
        if r.get("kind") == "feed" and r["message"].get("source") == "speech"
    ]
    assert len(spoken) == 1
    assert spoken[0]["chosen"] == 1 and spoken[0]["confidence"] == 0.3
    assert [a["text"] for a in spoken[0]["alternatives"]] == [a["text"] for a in HEARD]

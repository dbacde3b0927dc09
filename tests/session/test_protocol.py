"""The websocket protocol: parsing refuses what it must, and its docs are current."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from app.session.decoding import parse_input
from app.session.protocol import (
    EVENT_ADAPTER,
    INPUT_TYPES,
    SCHEMA_PATH,
    CreateSession,
    ProtocolError,
    SeekControl,
    SpeedControl,
    UtteranceInput,
    protocol_json_schema,
)
from core.tours.format import OdometryMessage, UtteranceMessage

DOC = Path(__file__).resolve().parents[2] / "docs" / "protocol.md"


def test_schema_file_is_generated_from_the_models() -> None:
    assert json.loads(SCHEMA_PATH.read_text()) == protocol_json_schema(), (
        "docs/protocol.schema.json is stale: run `semantic-maps schema --protocol`"
    )


def test_doc_names_every_message_and_event_type() -> None:
    text = DOC.read_text()
    events = EVENT_ADAPTER.json_schema()["discriminator"]["mapping"]
    for kind in [*INPUT_TYPES, *events]:
        assert re.search(rf"`{kind}`", text), kind


def test_sensor_messages_are_the_tour_format_models() -> None:
    message = parse_input('{"type":"odometry","t":1.5,"x":1,"y":2,"theta":0.1}', 1000)
    assert message == OdometryMessage(t=1.5, x=1, y=2, theta=0.1)


def test_an_utterance_without_time_is_stamped_when_applied() -> None:
    unstamped = parse_input('{"type":"utterance","text":"This is the gym"}', 1000)
    assert unstamped == UtteranceInput(text="This is the gym")
    assert unstamped.stamped(7.5) == UtteranceMessage(t=7.5, text="This is the gym")
    timed = parse_input('{"type":"utterance","t":2,"text":"This is the gym"}', 1000)
    assert timed == UtteranceMessage(t=2.0, text="This is the gym")


@pytest.mark.parametrize(
    "raw, reason",
    [
        ('{"type":"odometry","t":NaN,"x":0,"y":0,"theta":0}', "NaN is not a valid number"),
        ('{"type":"odometry","t":0,"x":-Infinity,"y":0,"theta":0}', "-Infinity is not a valid"),
        ('{"type":"odometry","t":1e400,"x":0,"y":0,"theta":0}', "1e400 is out of range"),
        ('{"type":"scan","t":0,"ranges":[-1.0]}', "ranges must be >= 0"),
        ('{"type":"odometry","t":0,"x":0,"y":0}', "odometry: theta: Field required"),
        ('{"type":"odometry","t":0,"x":0,"y":0,"theta":0,"z":1}', "z: Extra inputs"),
        ('"odometry"', "must be a JSON object"),
        ("{}", "unknown message type None"),
        ('{"type":"true_pose","t":0,"x":0,"y":0,"theta":0}', "unknown message type 'true_pose'"),
        ('{"type":"step","nodes":0}', "step: nodes: Input should be greater than or equal to 1"),
        ('{"type":"seek","node":1,"t":2}', "give exactly one of node and t"),
        (
            '{"type":"speed","factor":-1}',
            "a speed is 0 or 'max' (as fast as possible) or 0.1-100.0",
        ),
        ('{"type":"speed","factor":1e-300}', "a speed is 0 or 'max'"),
        (b"\xff\xfe", "not valid JSON"),
    ],
)
def test_refusals_say_why(raw: str | bytes, reason: str) -> None:
    with pytest.raises(ProtocolError, match=re.escape(reason)):
        parse_input(raw, 1000)


def test_oversize_messages_are_refused_before_parsing() -> None:
    with pytest.raises(ProtocolError, match="message of 1001 bytes exceeds the limit of 1000"):
        parse_input("{" + " " * 999 + "}", 1000)


def test_controls() -> None:
    assert parse_input('{"type":"seek","t":3}', 100) == SeekControl(t=3.0)
    assert parse_input('{"type":"speed","factor":"max"}', 100) == SpeedControl(factor="max")
    with pytest.raises(ValueError, match="exactly one of tour"):
        CreateSession()

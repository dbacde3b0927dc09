"""Bounded decoding: frames that would exhaust the decoder are refused before it runs, with
a reason, and ordinary frames decode as before."""

from __future__ import annotations

import json
import time

import pytest

from app.session.decoding import (
    MAX_CONTAINERS,
    MAX_DEPTH,
    decode_json,
    nesting_refusal,
    parse_input,
)
from app.session.errors import ProtocolError
from app.session.protocol import StepControl


@pytest.mark.parametrize(
    "raw, reason",
    [
        ("[" * 100_000 + "]" * 100_000, f"nested more than {MAX_DEPTH} levels"),
        ('{"a":' * 5000 + "1" + "}" * 5000, f"nested more than {MAX_DEPTH} levels"),
        ('{"type":"step","nodes":' + "4" * 4301 + "}", "integer of 4301 digits is out of range"),
        ('{"type":"odometry","t":1e999,"x":0,"y":0,"theta":0}', "1e999 is out of range"),
        ('{"type":"step","nodes":' + "9" * 20 + "}", "integer of 20 digits"),
    ],
)
def test_hostile_frames_are_refused_quickly(raw: str, reason: str) -> None:
    start = time.perf_counter()
    with pytest.raises(ProtocolError, match=reason):
        decode_json(raw, 2**20)
    assert time.perf_counter() - start < 2.0  # a guard against quadratic scans, not a claim


def test_brackets_inside_strings_do_not_count_as_nesting() -> None:
    text = "[" * 40 + '\\"' + "{" * 40
    data = decode_json(json.dumps({"type": "utterance", "text": text}), 10_000)
    assert data["text"] == text
    assert nesting_refusal(json.dumps({"text": "[[[" * 30}).encode()) is None
    escaped = b'{"a":"\\\\"' + b"[" * (MAX_DEPTH + 1)  # the string ends after \\\\
    assert nesting_refusal(escaped) == f"JSON nested more than {MAX_DEPTH} levels deep"


def test_nesting_up_to_the_limit_decodes() -> None:
    assert decode_json('{"a":' + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1) + "}", 1000)
    assert parse_input('{"type":"step","nodes":12}', 100) == StepControl(nodes=12)


def test_wide_frames_are_refused_at_the_container_limit() -> None:
    raw = "[" + ",".join(["[]"] * 300_000) + "]"
    with pytest.raises(ProtocolError, match=f"more than {MAX_CONTAINERS} arrays and objects"):
        decode_json(raw, 2**20)
    quoted = json.dumps({"type": "utterance", "text": '\\"[' * 100_000})
    assert decode_json(quoted, 2**20)["text"] == '\\"[' * 100_000

"""Decoding input: one websocket frame (or REST query) to a typed protocol message.

The JSON is bounded: size, nesting and number length are checked before ``json.loads``
runs, so no frame can exhaust the stack, the CPU or the memory.

Python's decoder recurses once per nested array or object and converts integers of any
length (quadratic in the digits); both are refused here with a ``ProtocolError``, as are
NaN, infinities and float literals that overflow to them.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

from pydantic import ValidationError

from app.session.errors import ProtocolError
from app.session.protocol import INPUT_ADAPTER, INPUT_TYPES, Control, Input, UtteranceInput
from core.tours.io import describe_validation_error

MAX_DEPTH = 16  # a scan with its own laser and mount nests 3 deep
MAX_CONTAINERS = 256  # arrays and objects; a scan message holds five
MAX_INT_DIGITS = 19  # fits an int64
_TOKENS = re.compile(rb'[\[\]{}"]')


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ProtocolError(f"number {text[:40]} is out of range (numbers must be finite)")
    return value


def _bounded_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise ProtocolError(
            f"integer of {len(text)} digits is out of range (at most {MAX_INT_DIGITS} digits)"
        )
    return int(text)


def _no_constants(name: str) -> float:
    raise ProtocolError(f"{name} is not a valid number (numbers must be finite)")


def nesting_refusal(raw: bytes) -> str | None:
    """Why ``raw`` nests too much (over ``MAX_DEPTH`` levels or ``MAX_CONTAINERS`` arrays and
    objects; brackets inside strings do not count), or None. Stops at the first excess and
    skips strings with ``bytes.find``, so even a hostile megabyte costs little."""
    if raw.count(b"[") + raw.count(b"{") <= MAX_DEPTH:
        return None
    depth = containers = at = 0
    while match := _TOKENS.search(raw, at):
        token, at = match.group(), match.end()
        if token == b'"':
            at = _string_end(raw, at)
        elif token in (b"[", b"{"):
            depth, containers = depth + 1, containers + 1
            if depth > MAX_DEPTH:
                return f"JSON nested more than {MAX_DEPTH} levels deep"
            if containers > MAX_CONTAINERS:
                return f"more than {MAX_CONTAINERS} arrays and objects in one message"
        else:
            depth -= 1
    return None


def _string_end(raw: bytes, start: int) -> int:
    """The index after the quote closing the string that starts at ``start``."""
    end = raw.find(b'"', start)
    while end > 0:
        escape = end
        while escape > start and raw[escape - 1] == 0x5C:  # backslashes before the quote
            escape -= 1
        if (end - escape) % 2 == 0:
            return end + 1
        end = raw.find(b'"', end + 1)
    return len(raw)


def decode_json(raw: str | bytes, max_bytes: int) -> dict:
    """One JSON object of at most ``max_bytes`` and ``MAX_DEPTH`` levels, finite numbers."""
    data = raw.encode("utf-8", "surrogatepass") if isinstance(raw, str) else raw
    if len(data) > max_bytes:
        raise ProtocolError(f"message of {len(data)} bytes exceeds the limit of {max_bytes} bytes")
    if refusal := nesting_refusal(data):
        raise ProtocolError(refusal)
    try:
        value = json.loads(
            data, parse_constant=_no_constants, parse_float=_finite, parse_int=_bounded_int
        )
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ProtocolError(f"not valid JSON ({getattr(error, 'msg', error)})") from None
    except RecursionError:  # a depth the scan above missed: still a refusal, never a crash
        raise ProtocolError(f"JSON nested too deep (at most {MAX_DEPTH} levels)") from None
    if not isinstance(value, dict):
        raise ProtocolError("a message must be a JSON object with a 'type'")
    return value


def parse_input(raw: str | bytes, max_bytes: int) -> Input | Control:
    """Decode and validate one input message; ProtocolError says what is wrong.

    An utterance with a ``t`` is the tour format's ``UtteranceMessage``; without one it
    stays an ``UtteranceInput``, stamped by the session's worker when it applies it.
    """
    return parse_data(decode_json(raw, max_bytes))


def parse_data(data: dict) -> Input | Control:
    """Validate one decoded input message (see ``parse_input``)."""
    kind = data.get("type")
    if kind not in INPUT_TYPES:
        raise ProtocolError(
            f"unknown message type {kind[:40] if isinstance(kind, str) else kind!r}"
            f" (expected one of {', '.join(INPUT_TYPES)})"
        )
    try:
        parsed = INPUT_ADAPTER.validate_python(data)
    except ValidationError as error:
        raise ProtocolError(describe_validation_error(error, kind)) from None
    if isinstance(parsed, UtteranceInput) and parsed.t is not None:
        return parsed.stamped(parsed.t)
    return parsed


def parse_numbered(raw: str | bytes, max_bytes: int) -> tuple[Input | Control, int | None]:
    """``parse_input``, and the sender's sequence number ``seq`` if the message has one (an
    integer from 0 to 2**63 - 1; it is not part of the message itself)."""
    data = decode_json(raw, max_bytes)
    seq = data.pop("seq", None)
    if seq is not None and (type(seq) is not int or not 0 <= seq < 2**63):
        raise ProtocolError(f"seq must be an integer from 0 to 2**63 - 1, not {seq!r}")
    return parse_data(data), seq


def control_from(model: type[Control], **fields: Any) -> Control:
    """A control message from REST query parameters; ProtocolError says what is wrong."""
    try:
        return model(**fields)
    except ValidationError as error:
        kind = model.model_fields["type"].default
        raise ProtocolError(describe_validation_error(error, kind)) from None

"""Reading a line in one pass (``validate_json``) gives the two-step path's messages (json
then ``validate_python``) bit for bit, accepts what it accepted, and progress needs no
second pass over the file."""

from __future__ import annotations

import gzip
import itertools
import json
import random
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.errors import TourFormatError
from core.tours.format import MESSAGE_ADAPTER, LaserGeometry, Provenance, TourHeader
from core.tours.io import TourReader, count_messages, encode_line, parse_message
from core.tours.samples import resolve_tour

LINES = 3000
MESSAGES = 20000


def two_step(line: str):
    return MESSAGE_ADAPTER.validate_python(json.loads(line))


def tour_lines(name: str) -> list[str]:
    with gzip.open(resolve_tour(name), "rt", encoding="utf-8") as file:
        return list(itertools.islice(file, 1, LINES + 1))


@pytest.mark.parametrize("tour", ["stata_floor8", "intel", "stata_floor1_spoken"])
def test_one_pass_gives_the_two_step_messages_bit_for_bit(tour: str) -> None:
    """A simulated tour, a real log (missing returns, odometry with its scans) and one with
    speech: every message equal, and written back to the same text (floats by repr)."""
    for line in tour_lines(tour):
        one, two = parse_message(line), two_step(line)
        assert type(one) is type(two) and one == two and encode_line(one) == encode_line(two)


digits = st.integers(min_value=0, max_value=10**25)


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(["", "-"]),
    digits,
    digits,
    st.integers(min_value=-330, max_value=310),
    st.sampled_from(["e", "E", "e+"]),
)
def test_numbers_written_any_way_parse_to_the_same_floats(
    sign: str, whole: int, fraction: int, exponent: int, mark: str
) -> None:
    """Long mantissas, subnormals, overflow and integers: the one-pass parser rounds every
    decimal as ``json.loads`` does, or refuses it as the two-step path does."""
    for number in (f"{sign}{whole}", f"{sign}{whole}.{fraction}{mark}{exponent}"):
        line = f'{{"type": "scan", "t": 0, "ranges": [{number.lstrip("-")}, null, 1]}}'
        odometry = f'{{"type": "odometry", "t": 1, "x": {number}, "y": 0, "theta": 0}}'
        for text in (line, odometry):
            try:
                expected = two_step(text)
            except ValueError:  # ValidationError included: refused both ways
                with pytest.raises(TourFormatError):
                    parse_message(text)
                continue
            assert encode_line(parse_message(text)) == encode_line(expected)


def test_what_only_json_loads_reads_is_still_read() -> None:
    """A lone surrogate escape: the one-pass parser refuses it, the two-step path reads it."""
    line = '{"type": "utterance", "t": 0, "text": "x \\ud800"}'
    assert parse_message(line) == two_step(line)
    assert parse_message(line).text == "x \ud800"


def test_a_bad_line_is_named_as_before() -> None:
    with pytest.raises(TourFormatError, match=r"^tour.jsonl:7: not valid JSON"):
        parse_message('{"type": "odometry", "t": 0,', "tour.jsonl", 7)


@pytest.mark.parametrize("name", ["tour.jsonl", "tour.jsonl.gz"])
def test_fraction_read_rises_to_one_without_counting_lines(tmp_path: Path, name: str) -> None:
    header = TourHeader(
        name="t",
        laser=LaserGeometry(angle_min=-1.0, angle_increment=0.5, beam_count=5, range_max=9),
        provenance=Provenance(source="test", generator="test"),
        license="CC0-1.0",
    )
    rng = random.Random(0)  # incompressible enough that gzip reads it in many blocks
    ranges = ([round(rng.uniform(0, 9), 6) for _ in range(5)] for _ in range(MESSAGES))
    text = encode_line(header) + "\n"
    text += "".join(f'{{"type": "scan", "t": {k}, "ranges": {r}}}\n' for k, r in enumerate(ranges))
    path = tmp_path / name
    path.write_bytes(
        gzip.compress(text.encode(), mtime=0) if name.endswith(".gz") else text.encode()
    )
    with TourReader(path) as reader:
        fractions = [reader.fraction_read() for _ in reader]
    assert len(fractions) == count_messages(path) == MESSAGES
    assert 0.0 < fractions[0] < 0.5 and fractions == sorted(fractions) and fractions[-1] == 1.0
    assert reader.fraction_read() == 1.0  # closed: all of it

"""The tour format: exact round trips, streaming, and clear errors on malformed lines."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from core.errors import SemanticMapsError, TourFormatError
from core.tours.format import (
    LaserGeometry,
    OdometryMessage,
    Pose2,
    Provenance,
    Region,
    ScanMessage,
    TourHeader,
    TruePoseMessage,
    TrueRelationMessage,
    UtteranceMeaning,
    UtteranceMessage,
)
from core.tours.io import TourReader, TourWriter, encode_line, write_tour

BEAMS = 5
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
small = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)
text = st.text(max_size=40)


def make_header(beams: int = BEAMS, **changes) -> TourHeader:
    fields = dict(
        name="test tour",
        description="unit test",
        laser=LaserGeometry(
            mount=Pose2(x=0.1, y=0.0, theta=0.0),
            angle_min=-math.pi / 2,
            angle_increment=math.pi / beams,
            beam_count=beams,
            range_max=30.0,
        ),
        provenance=Provenance(source="test", generator="pytest"),
        license="CC0-1.0",
        regions=[
            Region(
                id="R1", label="Carrie's office", type="office", polygon=[(0, 0), (4, 0), (4, 3)]
            )
        ],
    )
    return TourHeader(**(fields | changes))


meanings = st.builds(
    UtteranceMeaning,
    kind=st.sampled_from(["egocentric", "allocentric"]),
    figure_region=text,
    relation=st.none() | text,
    landmark_region=st.none() | text,
    anticipatory=st.booleans(),
)
message_bodies = st.one_of(
    st.builds(OdometryMessage, t=st.just(0.0), x=finite, y=finite, theta=finite),
    st.builds(
        ScanMessage,
        t=st.just(0.0),
        ranges=st.lists(st.none() | st.floats(0, 1e4), min_size=BEAMS, max_size=BEAMS),
        odom=st.none() | st.builds(Pose2, x=finite, y=finite, theta=finite),
    ),
    st.builds(
        UtteranceMessage,
        t=st.just(0.0),
        text=text,
        source=st.sampled_from(["typed", "speech"]),
        meaning=st.none() | meanings,
    ),
    st.builds(TruePoseMessage, t=st.just(0.0), x=finite, y=finite, theta=finite),
    st.builds(
        TrueRelationMessage, t=st.just(0.0), t1=small, t2=small, dx=finite, dy=finite, dtheta=finite
    ),
)


@st.composite
def tours(draw) -> list:
    bodies = draw(st.lists(message_bodies, max_size=25))
    times = sorted(draw(st.lists(small, min_size=len(bodies), max_size=len(bodies))))
    return [body.model_copy(update={"t": t}) for body, t in zip(bodies, times)]


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(messages=tours(), compressed=st.booleans())
def test_round_trip_is_exact(tmp_path: Path, messages: list, compressed: bool) -> None:
    path = tmp_path / ("tour.jsonl.gz" if compressed else "tour.jsonl")
    header = make_header()
    write_tour(path, header, messages)
    with TourReader(path) as reader:
        assert reader.header == header
        assert list(reader) == messages
    copy = tmp_path / ("copy" + "".join(path.suffixes))
    with TourReader(path) as reader:
        write_tour(copy, reader.header, reader)
    assert copy.read_bytes() == path.read_bytes()


def test_gzip_output_is_reproducible(tmp_path: Path) -> None:
    messages = [OdometryMessage(t=float(i), x=i, y=0, theta=0) for i in range(10)]
    write_tour(tmp_path / "a.jsonl.gz", make_header(), messages)
    write_tour(tmp_path / "b.jsonl.gz", make_header(), messages)
    assert (tmp_path / "a.jsonl.gz").read_bytes() == (tmp_path / "b.jsonl.gz").read_bytes()
    with gzip.open(tmp_path / "a.jsonl.gz", "rt") as file:
        assert json.loads(file.readline())["format"] == "semantic-maps-tour"


def test_missing_returns_are_null_and_nan(tmp_path: Path) -> None:
    scan = ScanMessage(t=0.0, ranges=[1.0, None, 2.0, 31.0, 0.5])
    assert '"ranges":[1.0,null,2.0,31.0,0.5]' in encode_line(scan)
    ranges = scan.ranges_m(range_max=30.0)
    assert ranges[0] == 1.0 and math.isnan(ranges[1]) and math.isnan(ranges[3])


def test_scans_with_their_own_geometry_read_back(tmp_path: Path) -> None:
    header = make_header()
    sub = header.laser.model_copy(update={"beam_count": 3, "angle_min": -1.0})
    messages = [
        ScanMessage(t=0.0, ranges=[1.0] * BEAMS),
        ScanMessage(t=0.1, ranges=[2.0, None, 2.5], laser=sub),
    ]
    write_tour(tmp_path / "mixed.jsonl", header, messages)
    with TourReader(tmp_path / "mixed.jsonl") as reader:
        back = list(reader)
    assert back == messages
    assert [m.geometry(header.laser).beam_count for m in back] == [BEAMS, 3]


def test_reading_streams_lazily(tmp_path: Path) -> None:
    path = tmp_path / "tour.jsonl"
    write_tour(
        path, make_header(), [OdometryMessage(t=float(i), x=i, y=0, theta=0) for i in range(5)]
    )
    with path.open("a") as file:
        file.write("this is not json\n")
    with TourReader(path) as reader:
        iterator = iter(reader)
        assert [next(iterator).t for _ in range(5)] == [0.0, 1.0, 2.0, 3.0, 4.0]
        with pytest.raises(TourFormatError):
            next(iterator)


def write_lines(path: Path, lines: list[str]) -> Path:
    path.write_text(encode_line(make_header()) + "\n" + "".join(f"{line}\n" for line in lines))
    return path


@pytest.mark.parametrize(
    ("line", "reason"),
    [
        ('{"type": "odometry", "t": 0, "x": 1', "not valid JSON"),
        ("[1, 2, 3]", "must be a JSON object"),
        ('{"type": "laser", "t": 0}', "does not match any of the expected tags"),
        ('{"type": "odometry", "t": 0, "x": 1, "y": 2}', "odometry: theta: Field required"),
        ('{"type": "odometry", "t": 0, "x": "one", "y": 2, "theta": 0}', "odometry: x:"),
        ('{"type": "odometry", "t": NaN, "x": 1, "y": 2, "theta": 0}', "odometry: t:"),
        ('{"type": "scan", "t": 0, "ranges": [1, 2, 3]}', "3 ranges, the header's laser has 5"),
        ('{"type": "scan", "t": 0, "ranges": [1, -2, 3, 4, 5]}', "ranges must be >= 0"),
        (
            '{"type": "scan", "t": 0, "ranges": [1, 2], "laser": {"angle_min": 0,'
            ' "angle_increment": 0.1, "beam_count": 3, "range_max": 9}}',
            "2 ranges, the scan's own laser has 3 beams",
        ),
        ('{"type": "utterance", "t": 0, "text": "hi", "source": "shouted"}', "utterance: source"),
        ('{"type": "odometry", "t": 0, "x": 1, "y": 2, "theta": 0, "z": 3}', "z: Extra inputs"),
    ],
)
def test_malformed_line_names_file_line_and_reason(tmp_path: Path, line: str, reason: str) -> None:
    good = '{"type": "odometry", "t": 0, "x": 0, "y": 0, "theta": 0}'
    path = write_lines(tmp_path / "bad.jsonl", [good, line])
    with pytest.raises(TourFormatError) as caught, TourReader(path) as reader:
        list(reader)
    assert str(caught.value).startswith(f"{path}:3: ")
    assert reason in str(caught.value)
    assert caught.value.location == 3 and isinstance(caught.value, SemanticMapsError)


def test_time_going_backwards_is_an_error(tmp_path: Path) -> None:
    lines = [
        '{"type": "odometry", "t": 5, "x": 0, "y": 0, "theta": 0}',
        '{"type": "odometry", "t": 4, "x": 0, "y": 0, "theta": 0}',
    ]
    with (
        pytest.raises(TourFormatError, match=r":3: odometry: time 4.0 is before"),
        TourReader(write_lines(tmp_path / "t.jsonl", lines)) as reader,
    ):
        list(reader)
    with (
        pytest.raises(TourFormatError, match="would precede"),
        TourWriter(tmp_path / "w.jsonl", make_header()) as writer,
    ):
        writer.write(OdometryMessage(t=5, x=0, y=0, theta=0))
        writer.write(OdometryMessage(t=4, x=0, y=0, theta=0))


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        ("", ":1: empty file"),
        (
            '{"type": "odometry", "t": 0, "x": 0, "y": 0, "theta": 0}\n',
            ":1: the first line must be",
        ),
        ('{"type": "header", "name": "x"}\n', ":1: header: laser: Field required"),
    ],
)
def test_bad_header(tmp_path: Path, content: str, reason: str) -> None:
    path = tmp_path / "h.jsonl"
    path.write_text(content)
    with pytest.raises(TourFormatError, match=reason):
        TourReader(path)


def test_newer_version_is_refused(tmp_path: Path) -> None:
    data = json.loads(encode_line(make_header())) | {"version": 3}
    path = tmp_path / "v3.jsonl"
    path.write_text(json.dumps(data) + "\n")
    with pytest.raises(TourFormatError, match="header: version"):
        TourReader(path)


def test_missing_file_is_a_project_error(tmp_path: Path) -> None:
    with pytest.raises(TourFormatError, match="cannot open"):
        TourReader(tmp_path / "nope.jsonl")


def test_messages_are_immutable() -> None:
    message = OdometryMessage(t=0, x=1, y=2, theta=3)
    with pytest.raises(ValidationError, match="frozen"):
        message.x = 5  # type: ignore[misc]

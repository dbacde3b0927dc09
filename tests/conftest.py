"""Shared fixtures: a small hand-made tour file, and the engine's kernels compiled first.

A server a test starts without a data folder of its own (in process or as a subprocess)
journals into a temporary default folder of this run ($XDG_DATA_HOME), never into the
user's: no run restores another's sessions. A folder from the user's environment is
dropped, so a test's own ``data_dir``/``sessions_dir`` always wins.
"""

from __future__ import annotations

import itertools
import math
import os
import tempfile
from pathlib import Path

import pytest

from core.config import EngineConfig
from core.mapping.engine import Engine
from core.tours.format import (
    LaserGeometry,
    OdometryMessage,
    Provenance,
    Region,
    ScanMessage,
    TourHeader,
    TruePoseMessage,
    UtteranceMeaning,
    UtteranceMessage,
)
from core.tours.io import TourReader, write_tour
from core.tours.samples import resolve_tour

os.environ.pop("SEMANTIC_MAPS_DATA_DIR", None)
os.environ.pop("SEMANTIC_MAPS_SESSIONS_DIR", None)
os.environ["XDG_DATA_HOME"] = tempfile.mkdtemp(prefix="semantic-maps-tests-")


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels() -> None:
    """The engine's numba kernels compiled, or loaded from their cache, before any test runs.
    In a fresh clone compiling them took 72 s (29 s at import, 43 s building the first
    engine); a test that waits a bounded time for a new session to answer spent its wait on
    the compiler (test_viewer_wiring, under ``pytest -n 2``, whose two workers compile at
    once). With the cache filled this is about 0.3 s."""
    with TourReader(resolve_tour("corridors")) as reader:
        Engine(reader.header, EngineConfig(particles=1))


def square_walk_messages(side_m: float = 10.0, steps: int = 40) -> list:
    """A robot walking a square at 1 m/s: odometry and truth agree, one scan a second."""
    messages = []
    for i in range(steps + 1):
        s = side_m * 4 * i / steps
        leg, along = divmod(s, side_m)
        corners = [(0, 0), (side_m, 0), (side_m, side_m), (0, side_m), (0, 0)]
        (x0, y0), (x1, y1) = corners[int(leg) % 4], corners[int(leg) % 4 + 1]
        x, y = x0 + (x1 - x0) * along / side_m, y0 + (y1 - y0) * along / side_m
        theta = math.pi / 2 * (int(leg) % 4)
        messages.append(OdometryMessage(t=s, x=x, y=y, theta=theta))
        messages.append(ScanMessage(t=s, ranges=[1.0, None, 2.0]))
        messages.append(TruePoseMessage(t=s, x=x, y=y, theta=theta))
    messages.insert(
        4,
        UtteranceMessage(
            t=1.0,
            text="This is the gym",
            meaning=UtteranceMeaning(kind="egocentric", figure_region="gym"),
        ),
    )
    messages.insert(
        8,
        UtteranceMessage(
            t=2.0,
            text="The lab is down the hall",
            source="speech",
            meaning=UtteranceMeaning(
                kind="allocentric",
                figure_region="gym",
                relation="down",
                landmark_region="gym",
                anticipatory=True,
            ),
        ),
    )
    return messages


@pytest.fixture
def square_tour(tmp_path: Path) -> Path:
    header = TourHeader(
        name="square",
        description="a 40 m square walk",
        laser=LaserGeometry(
            angle_min=-math.pi / 2, angle_increment=math.pi / 3, beam_count=3, range_max=30
        ),
        provenance=Provenance(source="test", generator="pytest"),
        license="CC0-1.0",
        regions=[Region(id="gym", label="gym", type="gym", polygon=[(0, 0), (5, 0), (5, 5)])],
    )
    path = tmp_path / "square.jsonl.gz"
    write_tour(path, header, square_walk_messages())
    return path


@pytest.fixture(scope="session")
def stata_floor1_start(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The first 2,500 messages of stata_floor1 as a tour file: about 30 nodes, utterances,
    truth and a few loop closures."""
    path = tmp_path_factory.mktemp("stata-floor1-start") / "stata_floor1.jsonl"
    with TourReader(resolve_tour("stata_floor1")) as reader:
        write_tour(path, reader.header, itertools.islice(reader, 2500))
    return path

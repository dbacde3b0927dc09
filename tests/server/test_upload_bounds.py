"""Uploads are bounded while they are read: a gzip bomb is refused having held one chunk, a
slot is checked before a byte is read, and no refused upload leaves a file behind."""

from __future__ import annotations

import gzip
import json
import time
import zlib
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.settings import Settings
from tests.server.conftest import rss_mb, stata_lines


def gzip_of(header: dict, filler: bytes, repeat: int) -> bytes:
    """A gzip member: the header line, then ``filler`` ``repeat`` times (compressed as it goes)."""
    packer = zlib.compressobj(9, zlib.DEFLATED, 31)  # 31: a gzip wrapper
    parts = [packer.compress(json.dumps(header).encode() + b"\n")]
    parts += [packer.compress(filler) for _ in range(repeat)]
    return b"".join([*parts, packer.flush()])


def uploads(client: TestClient) -> list[Path]:
    folder = client.app.state.manager.data_dir / "uploads"  # type: ignore[attr-defined]
    return sorted(folder.iterdir())


@pytest.fixture
def uploader(tmp_path: Path) -> Iterator[TestClient]:
    settings = Settings(particles=1, data_dir=tmp_path / "data", max_sessions=2)
    with TestClient(create_app(settings)) as client:
        yield client


def test_a_gzip_of_one_300_mb_line_is_refused_holding_one_chunk(uploader: TestClient) -> None:
    header, _ = stata_lines(0)
    bomb = gzip_of(header, b"a" * 2**20, 300)  # one line of 300 MB
    assert len(bomb) < 400_000
    before = rss_mb()
    response = uploader.post("/api/sessions/upload", params={"name": "bomb.gz"}, content=bomb)
    assert response.status_code == 422, response.text
    assert response.json()["detail"] == "bomb.gz: a line is longer than 4194304 bytes"
    assert rss_mb() - before < 100
    assert uploads(uploader) == [] and uploader.get("/api/sessions").json() == []


def test_a_gzip_of_100_mb_of_blank_lines_is_refused_at_once(uploader: TestClient) -> None:
    header, _ = stata_lines(0)
    blank = gzip_of(header, b"\n" * 2**20, 100)
    start = time.monotonic()
    response = uploader.post("/api/sessions/upload", params={"name": "blank.gz"}, content=blank)
    assert response.status_code == 422
    assert response.json()["detail"] == "blank.gz: more than 5000000 lines"
    assert time.monotonic() - start < 10  # it took 40 s of CPU before (a guard, not a claim)
    assert uploads(uploader) == []


def test_a_tour_without_messages_and_a_corrupt_gzip_are_refused(uploader: TestClient) -> None:
    header, _ = stata_lines(0)
    empty = gzip_of(header, b"\n", 1000)
    response = uploader.post("/api/sessions/upload", params={"name": "e.gz"}, content=empty)
    assert (response.status_code, response.json()["detail"]) == (
        422,
        "e.gz: the tour holds no message",
    )
    broken = gzip.compress(json.dumps(header).encode() + b"\n" * 10)[:-12] + b"\0" * 12
    response = uploader.post("/api/sessions/upload", params={"name": "b.gz"}, content=broken)
    assert response.status_code == 422 and "unreadable" in response.json()["detail"]
    assert uploads(uploader) == []


def test_a_full_server_refuses_an_upload_before_reading_it(
    uploader: TestClient, square_tour: Path
) -> None:
    header, _ = stata_lines(0)
    for _ in range(2):
        assert uploader.post("/api/sessions", json={"header": header}).status_code == 201
    response = uploader.post("/api/sessions/upload", content=square_tour.read_bytes())
    assert response.status_code == 429
    assert response.json() == {
        "code": "too_many_sessions",
        "detail": "at most 2 sessions; delete one",
    }
    assert uploads(uploader) == []

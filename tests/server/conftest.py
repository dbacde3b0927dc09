"""Shared fixtures of the server tests: a test client (open, or with tokens) and the first
messages of stata_floor1 to send as live input."""

from __future__ import annotations

import gzip
import itertools
import json
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.settings import Settings
from core.tours.samples import sample_tours_dir

STATA = sample_tours_dir() / "stata_floor1.jsonl.gz"


def stata_lines(count: int) -> tuple[dict, list[str]]:
    """The header and the first ``count`` sensor messages (no ground truth) of stata_floor1."""
    with gzip.open(STATA, "rt") as file:
        header = json.loads(next(file))
        sensor = (
            line for line in file if json.loads(line)["type"] in ("odometry", "scan", "utterance")
        )
        return header, list(itertools.islice(sensor, count))


def rss_mb() -> float:
    """This process's resident memory (MB), from /proc."""
    with open("/proc/self/status") as status:
        line = next(line for line in status if line.startswith("VmRSS:"))
    return int(line.split()[1]) / 1024


def wait_for_state(client: TestClient, sid: str, state: str) -> dict:
    for _ in range(400):
        info = client.get(f"/api/sessions/{sid}").json()
        if info["state"] == state:
            return info
        time.sleep(0.05)
    raise AssertionError(f"session {sid} never reached {state}: {info}")


def receive_until(ws, predicate: Callable[[dict], bool], limit: int = 2000) -> list[dict]:
    """Events from a socket up to the first one matching ``predicate``."""
    events = []
    for _ in range(limit):
        events.append(ws.receive_json())
        if predicate(events[-1]):
            return events
    raise AssertionError(f"no matching event in {limit}: {events[-5:]}")


@pytest.fixture
def client(tmp_path: Path) -> Iterator[TestClient]:
    settings = Settings(
        particles=3,
        sessions_dir=tmp_path / "sessions",
        snapshot_interval_s=0,
        max_message_bytes=64_000,
    )
    with TestClient(create_app(settings)) as test_client:
        yield test_client


@pytest.fixture
def secured(tmp_path: Path) -> Iterator[TestClient]:
    settings = Settings(
        particles=3, sessions_dir=tmp_path / "s", guide_token="g-secret", reviewer_token="r-secret"
    )
    with TestClient(create_app(settings)) as test_client:
        yield test_client

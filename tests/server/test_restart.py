"""Durability, end to end: a real ``semantic-maps serve`` is killed with SIGKILL halfway
through a live tour and started again on the same data folder; the session answers under
its id and, once the rest is streamed, its map is the map of a tour never interrupted."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from websockets.sync.client import connect

from tests.server.conftest import stata_lines

SERVE = [sys.executable, "-m", "app.cli.main", "serve"]
HEADER, LINES = stata_lines(500)
HALF = 250


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Server:
    """One ``semantic-maps serve`` process on a data folder."""

    def __init__(self, data_dir: Path, tour: Path, log: Path) -> None:
        self.port, viser_port = free_port(), free_port()
        env = {
            **os.environ,
            "SEMANTIC_MAPS_DATA_DIR": str(data_dir),
            "SEMANTIC_MAPS_PARTICLES": "2",
        }
        command = [*SERVE, "--tour", str(tour), "--port", str(self.port)]
        self.process = subprocess.Popen(
            [*command, "--viser-port", str(viser_port)],
            env=env,
            stdout=log.open("ab"),
            stderr=subprocess.STDOUT,
            cwd=Path(__file__).resolve().parents[2],
        )
        self.http = httpx.Client(base_url=f"http://127.0.0.1:{self.port}", timeout=60)
        for _ in range(600):
            try:
                if self.http.get("/api/sessions").status_code == 200:
                    return
            except httpx.TransportError:
                time.sleep(0.1)
        raise AssertionError(f"the server did not start: {log.read_text()[-2000:]}")

    def stream(self, session_id: str, lines: list[str]) -> None:
        url = f"ws://127.0.0.1:{self.port}/ws/sessions/{session_id}/input"
        with connect(url, max_size=None) as robot:
            for line in lines:
                robot.send(line)

    def wait(self, session_id: str, done: str, count: int) -> dict:
        for _ in range(1200):
            info = self.http.get(f"/api/sessions/{session_id}").json()
            if info.get("message_index") == count and info.get("state") == done:
                return info
            time.sleep(0.1)
        raise AssertionError(f"session {session_id} stopped at {info}")

    def snapshot(self, session_id: str) -> dict:
        return self.http.get(f"/api/sessions/{session_id}/snapshot").json()

    def kill(self) -> None:
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(30)
        self.http.close()

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                self.process.kill()
        self.http.close()


@pytest.fixture
def servers(tmp_path: Path) -> Iterator[list[Server]]:
    started: list[Server] = []
    yield started
    for server in started:
        server.stop()


@pytest.mark.parametrize("torn", [False, True], ids=["kill", "kill-mid-write"])
def test_a_killed_server_restores_its_live_session_exactly(
    tmp_path: Path, square_tour: Path, servers: list[Server], torn: bool
) -> None:
    data, log = tmp_path / "data", tmp_path / "serve.log"
    servers.append(first := Server(data, square_tour, log))
    created = first.http.post("/api/sessions", json={"header": HEADER})
    session_id = created.json()["id"]
    typed = json.dumps({"type": "utterance", "text": "This is the gym"})
    first.stream(session_id, [*LINES[:120], typed, *LINES[120:HALF]])
    first.wait(session_id, "live", HALF + 1)  # applied (and so journaled) before the kill
    first.kill()
    journal = data / "sessions" / session_id / "journal.jsonl"
    if torn:
        with journal.open("ab") as file:  # a record cut off by the crash
            file.write(b'5f3a09e1 {"seq":999,"kind":"feed","index":251,"mess')

    servers.append(second := Server(data, square_tour, log))
    restored = second.wait(session_id, "live", HALF + 1)
    assert restored["nodes"] > 0
    second.stream(session_id, [*LINES[HALF:], '{"type":"finish"}'])
    resumed = second.wait(session_id, "finished", len(LINES) + 1)

    straight_id = second.http.post("/api/sessions", json={"header": HEADER}).json()["id"]
    second.stream(straight_id, [*LINES[:120], typed, *LINES[120:], '{"type":"finish"}'])
    straight = second.wait(straight_id, "finished", len(LINES) + 1)
    assert {**resumed, "id": None} == {**straight, "id": None}
    assert second.snapshot(session_id) == second.snapshot(straight_id)
    assert "gym" in second.snapshot(session_id)["vocabulary"]

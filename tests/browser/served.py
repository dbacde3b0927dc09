"""``semantic-maps serve`` behind tokens, for the browser tests: started on free ports with
``SEMANTIC_MAPS_GUIDE_TOKEN`` / ``SEMANTIC_MAPS_REVIEWER_TOKEN``, driven over REST with
the guide's token in an ``Authorization`` header.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from tests.benchmarks.served_tour import ROOT, free_port, stop

GUIDE, REVIEWER = "guide-token-0123456789abcdef", "reviewer-token-0123456789abcdef"


@dataclass(frozen=True)
class Served:
    api: str
    viser: str
    viser_port: int
    log_path: Path
    token: str | None

    def call(self, method: str, path: str, token: str | None = None, body: bytes | None = None):
        """One REST call with ``token`` (default: the guide's); the decoded JSON body."""
        token = token or self.token
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        if body is not None:
            headers["Content-Type"] = "application/json"
        data = body if body is not None else (b"" if method in ("POST", "PUT") else None)
        request = urllib.request.Request(self.api + path, data, headers, method=method)
        with urllib.request.urlopen(request, timeout=30) as response:
            text = response.read()
        return json.loads(text) if text else None

    def sessions(self) -> list[dict]:
        return self.call("GET", "/api/sessions")

    def info(self, session_id: str) -> dict:
        return self.call("GET", f"/api/sessions/{session_id}")

    def control(self, session_id: str, action: str, **query: object) -> dict:
        params = "&".join(f"{k}={v}" for k, v in query.items())
        path = f"/api/sessions/{session_id}/replay/{action}" + (f"?{params}" if params else "")
        return self.call("POST", path)

    def events_url(self, session_id: str) -> str:
        base = self.api.replace("http://", "ws://", 1)
        suffix = f"?token={self.token}" if self.token else ""
        return f"{base}/ws/sessions/{session_id}/events{suffix}"

    def log_tail(self, lines: int = 40) -> str:
        text = self.log_path.read_text(errors="replace") if self.log_path.exists() else ""
        return "\n".join(text.splitlines()[-lines:])


@contextmanager
def serve(
    log_path: Path, tour: str = "stata_floor1", particles: int = 3, tokens: bool = True
) -> Iterator[Served]:
    """The server on free ports (tokens set unless ``tokens`` is False), stopped on exit."""
    host, port, viser_port = "127.0.0.1", free_port(), free_port()
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "SEMANTIC_MAPS_PARTICLES": str(particles)}
    env["SEMANTIC_MAPS_DATA_DIR"] = str(log_path.parent / "data")  # no journals of other runs
    for name in ("SEMANTIC_MAPS_GUIDE_TOKEN", "SEMANTIC_MAPS_REVIEWER_TOKEN"):
        env.pop(name, None)
    if tokens:
        env |= {"SEMANTIC_MAPS_GUIDE_TOKEN": GUIDE, "SEMANTIC_MAPS_REVIEWER_TOKEN": REVIEWER}
    command = [sys.executable, "-m", "app.cli.main", "serve", "--tour", tour]
    command += ["--host", host, "--port", str(port), "--viser-port", str(viser_port)]
    with open(log_path, "wb") as log:
        process = subprocess.Popen(command, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    served = Served(
        f"http://{host}:{port}",
        f"http://{host}:{viser_port}",
        viser_port,
        log_path,
        GUIDE if tokens else None,
    )
    try:
        _wait_until_up(process, served)
        yield served
    finally:
        stop(process)


def _wait_until_up(process: subprocess.Popen, served: Served, startup_s: float = 60.0) -> None:
    deadline = time.monotonic() + startup_s
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"serve exited with {process.returncode}:\n{served.log_tail()}")
        try:
            urllib.request.urlopen(served.viser, timeout=2).close()
            if served.sessions():
                return
        except (OSError, urllib.error.HTTPError):
            pass
        time.sleep(0.2)
    raise RuntimeError(f"serve did not come up in {startup_s:.0f} s:\n{served.log_tail()}")

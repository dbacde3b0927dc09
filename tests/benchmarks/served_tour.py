"""A real ``semantic-maps serve`` in a subprocess, for the browser test and the benchmark.

``serve_tour`` starts the server on free ports with one replay session and stops it on
exit; ``ServedTour`` holds its URLs and drives the session over REST. ``CHROMIUM`` and
``CHROMIUM_ARGS`` are how both open the viser page headless (Playwright).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port nobody listens on right now (the OS picks it)."""
    with socket.socket() as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


def http_json(method: str, url: str, timeout_s: float = 30.0) -> object:
    """One REST call; the decoded JSON body."""
    request = urllib.request.Request(url, method=method, data=b"" if method == "POST" else None)
    with urllib.request.urlopen(request, timeout=timeout_s) as response:
        return json.load(response)


@dataclass(frozen=True)
class ServedTour:
    """A running ``semantic-maps serve``: its API and viser URLs and its replay session."""

    api: str  # http://host:port
    viser: str  # http://host:viser_port
    session_id: str
    log_path: Path

    @property
    def session_url(self) -> str:
        return f"{self.api}/api/sessions/{self.session_id}"

    def socket_url(self, kind: str) -> str:
        """``events`` or ``input``: the session's websocket."""
        return f"{self.api.replace('http://', 'ws://', 1)}/ws/sessions/{self.session_id}/{kind}"

    def info(self) -> dict:
        return http_json("GET", self.session_url)

    def control(self, action: str, **query: object) -> dict:
        """POST ``/replay/{action}`` (play, pause, step, seek, speed) with query parameters."""
        params = "&".join(f"{k}={v}" for k, v in query.items())
        return http_json(
            "POST", f"{self.session_url}/replay/{action}" + (f"?{params}" if params else "")
        )

    def log_tail(self, lines: int = 30) -> str:
        text = self.log_path.read_text(errors="replace") if self.log_path.exists() else ""
        return "\n".join(text.splitlines()[-lines:])


@contextmanager
def serve_tour(
    tour: str = "stata_floor1",
    particles: int | None = None,
    log_path: Path | None = None,
    startup_s: float = 60.0,
) -> Iterator[ServedTour]:
    """``semantic-maps serve --tour TOUR`` in a subprocess on free ports, stopped on exit.

    ``particles`` goes in as ``SEMANTIC_MAPS_PARTICLES`` (None: the server's default).
    The session replays at once (1x); the caller sets the speed.
    """
    host, port, viser_port = "127.0.0.1", free_port(), free_port()
    log_path = log_path or Path(tempfile.mkstemp(prefix="serve-", suffix=".log")[1])
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    # a data folder of its own: no journals of other runs are restored, none are left behind
    env["SEMANTIC_MAPS_DATA_DIR"] = tempfile.mkdtemp(prefix="serve-data-")
    if particles is not None:
        env["SEMANTIC_MAPS_PARTICLES"] = str(particles)
    command = [
        sys.executable,
        "-m",
        "app.cli.main",
        "serve",
        "--tour",
        tour,
        "--host",
        host,
        "--port",
        str(port),
        "--viser-port",
        str(viser_port),
    ]
    with open(log_path, "wb") as log:
        process = subprocess.Popen(command, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    served = None
    try:
        served = _wait_until_up(process, host, port, viser_port, log_path, startup_s)
        yield served
    finally:
        stop(process)


def _wait_until_up(
    process: subprocess.Popen,
    host: str,
    port: int,
    viser_port: int,
    log_path: Path,
    startup_s: float,
) -> ServedTour:
    api, deadline = f"http://{host}:{port}", time.monotonic() + startup_s
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(
                f"serve exited with {process.returncode}:\n{log_path.read_text(errors='replace')}"
            )
        try:
            sessions = http_json("GET", f"{api}/api/sessions", timeout_s=2)
            urllib.request.urlopen(f"http://{host}:{viser_port}", timeout=2).close()
        except OSError:
            time.sleep(0.2)
            continue
        if sessions:
            return ServedTour(api, f"http://{host}:{viser_port}", sessions[0]["id"], log_path)
        time.sleep(0.2)
    raise RuntimeError(
        f"serve did not come up in {startup_s:.0f} s:\n{log_path.read_text(errors='replace')}"
    )


def stop(process: subprocess.Popen) -> None:
    """End a server subprocess: SIGTERM, then SIGKILL if it has not exited in 15 s."""
    process.terminate()
    try:
        process.wait(15)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(5)

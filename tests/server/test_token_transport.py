"""The clients send their token in a header, never in a URL: a real server's access log
(uvicorn's, as ``serve`` runs it) holds no token after ``stream`` fed a live session."""

from __future__ import annotations

import logging
import socket
import threading
import time
from pathlib import Path

import uvicorn

from app.clients.streamer import main_stream
from app.server.factory import create_app
from app.settings import Settings

GUIDE = "guide-token-0123456789"


class Recorder(logging.Handler):
    def __init__(self) -> None:
        super().__init__()
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.append(record.getMessage())


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_stream_sends_its_token_in_a_header(tmp_path: Path, square_tour: Path) -> None:
    port = free_port()
    settings = Settings(
        particles=1, data_dir=tmp_path, port=port, guide_token=GUIDE, reviewer_token="r" * 20
    )
    app = create_app(settings)
    config = uvicorn.Config(app, host="127.0.0.1", port=port, log_level="info")
    server = uvicorn.Server(config)
    recorder = Recorder()
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        while not server.started:
            time.sleep(0.02)
        logging.getLogger("uvicorn.access").addHandler(recorder)
        logging.getLogger("uvicorn.error").addHandler(recorder)
        code, text = main_stream(str(square_tour), f"http://127.0.0.1:{port}", 0, GUIDE)
        assert code == 0, text
        (session,) = app.state.manager.list()
        assert session.info().message_index == 84
        code, text = main_stream(str(square_tour), f"http://127.0.0.1:{port}", 0, "wrong" * 4)
        assert code != 0 and "401" in text
    finally:
        server.should_exit = True
        thread.join(10)
        for name in ("uvicorn.access", "uvicorn.error"):
            logging.getLogger(name).removeHandler(recorder)
    requests = [line for line in recorder.lines if "/api/sessions" in line or "/ws/" in line]
    assert any("POST /api/sessions" in line for line in requests), recorder.lines
    assert all(GUIDE not in line and "token=" not in line for line in recorder.lines)

"""Delivery a robot can trust: numbered input is acked once applied, a number sent again
(after a reconnect, or a restart) is acked as a duplicate and not applied twice, and a
refusal names the number it refuses."""

from __future__ import annotations

import json
from pathlib import Path

from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.settings import Settings
from tests.server.conftest import stata_lines


def numbered(line: str, seq: int) -> str:
    return json.dumps({**json.loads(line), "seq": seq})


def test_numbered_input_is_acked_once_and_never_applied_twice(tmp_path: Path) -> None:
    header, lines = stata_lines(80)
    settings = Settings(particles=1, data_dir=tmp_path, snapshot_interval_s=0)
    with TestClient(create_app(settings)) as client:
        sid = client.post("/api/sessions", json={"header": header}).json()["id"]
        with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
            for k, line in enumerate(lines[:50]):
                robot.send_text(numbered(line, k))
            acks = [robot.receive_json() for _ in range(50)]
        assert [(a["type"], a["input_seq"], a["duplicate"]) for a in acks] == [
            ("ack", k, False) for k in range(50)
        ]
        with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:  # reconnected
            for k in range(45, 50):  # the robot resends what it has no ack for... and more
                robot.send_text(numbered(lines[k], k))
            resent = [robot.receive_json() for _ in range(5)]
            assert all(a["type"] == "ack" and a["duplicate"] for a in resent)
            robot.send_text(numbered(lines[0], 50))  # a new number, but time went back
            refused = robot.receive_json()
            assert refused["type"] == "error" and refused["input_seq"] == 50
            assert "before the previous message" in refused["reason"]
            robot.send_text(json.dumps({**json.loads(lines[50]), "seq": -3}))
            assert "seq must be an integer" in robot.receive_json()["reason"]
        assert client.get(f"/api/sessions/{sid}").json()["message_index"] == 50

    with TestClient(create_app(settings)) as client:  # a restart remembers the numbers
        with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
            robot.send_text(numbered(lines[49], 49))
            assert robot.receive_json()["duplicate"] is True
            for k in range(51, 80):
                robot.send_text(numbered(lines[k - 1], k))
            acks = [robot.receive_json() for _ in range(29)]
            assert [a["input_seq"] for a in acks] == list(range(51, 80))
            robot.send_text('{"type":"finish","seq":80}')
            finished = robot.receive_json()
            assert (finished["type"], finished["input_seq"], finished["duplicate"]) == (
                "ack",
                80,
                False,
            )
        info = client.get(f"/api/sessions/{sid}").json()
        assert (info["state"], info["message_index"]) == ("finished", 79)


class DroppingProxy:
    """A TCP proxy to ``port`` that cuts the first websocket connection after ``cut_bytes``
    bytes from the client (a robot's network dropping; frames are deflated, so a few hundred
    bytes hold dozens of messages), in a thread of its own."""

    def __init__(self, port: int, cut_bytes: int) -> None:
        import asyncio
        import threading

        self.upstream, self.cut_bytes, self.cuts = port, cut_bytes, 0
        self.loop = asyncio.new_event_loop()
        started = threading.Event()

        async def serve() -> None:
            self.server = await asyncio.start_server(self._pipe, "127.0.0.1", 0)
            self.port = self.server.sockets[0].getsockname()[1]
            started.set()

        self.thread = threading.Thread(
            target=lambda: (self.loop.run_until_complete(serve()), self.loop.run_forever()),
            daemon=True,
        )
        self.thread.start()
        started.wait(10)

    async def _pipe(self, reader, writer) -> None:  # noqa: ANN001 - asyncio streams
        import asyncio

        up_reader, up_writer = await asyncio.open_connection("127.0.0.1", self.upstream)
        first = await reader.read(65536)
        cut = first.startswith(b"GET /ws/") and self.cuts == 0
        self.cuts += cut
        up_writer.write(first)

        async def forward(src, dst, limit: float) -> None:  # noqa: ANN001
            passed = 0
            while data := await src.read(65536):
                passed += len(data)
                if passed > limit:
                    break
                dst.write(data)
                await dst.drain()
            for side in (writer, up_writer):
                side.close()

        await asyncio.gather(
            forward(reader, up_writer, self.cut_bytes if cut else float("inf")),
            forward(up_reader, writer, float("inf")),
            return_exceptions=True,
        )

    def close(self) -> None:
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(10)


def test_the_streamer_resumes_after_a_dropped_connection(tmp_path: Path, square_tour: Path) -> None:
    import threading
    import time

    import uvicorn

    from app.clients.streamer import main_stream
    from tests.server.test_restart import free_port

    port = free_port()
    app = create_app(Settings(particles=1, data_dir=tmp_path, port=port))
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="error"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    proxy = None
    try:
        while not server.started:
            time.sleep(0.02)
        proxy = DroppingProxy(port, cut_bytes=600)
        code, text = main_stream(str(square_tour), f"http://127.0.0.1:{proxy.port}", speed=0)
        assert proxy.cuts == 1
        assert code == 0, text
        assert "resumed after 1 dropped connection(s)" in text
        (session,) = app.state.manager.list()
        for _ in range(200):
            if session.info().state == "finished":
                break
            time.sleep(0.05)
        info = session.info()  # every message once: none lost, none applied twice
        assert (info.state, info.message_index) == ("finished", 84)
    finally:
        if proxy is not None:
            proxy.close()
        server.should_exit = True
        thread.join(10)

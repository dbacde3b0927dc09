"""A bounded fuzz of the input socket (hypothesis, a few thousand frames): every frame is
answered or taken, never a 5xx or a dropped socket; the worker lives, memory stays bounded,
and a valid utterance afterwards still gets its events."""

from __future__ import annotations

import json
from pathlib import Path

from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.server.factory import create_app
from app.session.protocol import INPUT_TYPES
from app.settings import Settings
from tests.server.conftest import receive_until, rss_mb, stata_lines

SCALARS = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20)
JSON = st.recursive(
    SCALARS,
    lambda inner: (
        st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=5)
    ),
    max_leaves=30,
)
FIELDS = st.sampled_from(["t", "x", "y", "theta", "ranges", "text", "nodes", "node", "factor"])
TYPED = st.builds(
    lambda kind, fields: json.dumps({**fields, "type": kind}, allow_nan=True),
    st.sampled_from([*(t for t in INPUT_TYPES if t != "finish"), "header", "true_pose"]),
    st.dictionaries(FIELDS, JSON, max_size=5),
)
FRAMES = (
    TYPED
    | JSON.map(lambda value: json.dumps(value, allow_nan=True))
    | st.text(max_size=200)
    | st.binary(max_size=200)
    | st.integers(1, 3000).map(lambda depth: "[" * depth + "]" * depth)
)


def test_fuzzed_frames_never_break_the_socket_or_the_session(tmp_path: Path) -> None:
    header, lines = stata_lines(40)
    app_settings = Settings(particles=1, data_dir=tmp_path, max_message_bytes=64_000)
    with TestClient(create_app(app_settings)) as client:
        sid = client.post("/api/sessions", json={"header": header}).json()["id"]
        session = client.app.state.manager.get(sid)  # type: ignore[attr-defined]
        before = rss_mb()
        with client.websocket_connect(f"/ws/sessions/{sid}/input") as robot:
            for line in lines:
                robot.send_text(line)
            probes = iter(range(10**9))

            @settings(
                max_examples=2000,
                deadline=None,
                database=None,
                suppress_health_check=[HealthCheck.too_slow],
            )
            @given(FRAMES)
            def send(frame: str | bytes) -> None:
                if isinstance(frame, bytes):
                    robot.send_bytes(frame)
                else:
                    robot.send_text(frame)
                probe = f"probe-{next(probes)}"
                robot.send_text(json.dumps({"type": probe}))
                for _ in range(100):  # refusals come back in order, then the probe's
                    event = robot.receive_json()
                    assert event["type"] == "error" and event["reason"]
                    if probe in event["reason"]:
                        return
                raise AssertionError("the probe was never answered")

            send()
            info = session.info()
            assert info.state == "live" and info.error is None
            with client.websocket_connect(f"/ws/sessions/{sid}/events") as events:
                events.receive_json()
                robot.send_text('{"type":"utterance","text":"This is the gym"}')
                said = receive_until(events, lambda e: e.get("text") == "This is the gym")
                assert said[-1]["status"] == "received"
        assert client.get(f"/api/sessions/{sid}").status_code == 200
        assert rss_mb() - before < 300

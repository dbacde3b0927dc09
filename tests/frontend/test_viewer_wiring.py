"""How ``serve`` wires the viewer: refusing an open door, tokens made once, the viewer's
commands as session commands (clamped, refused with a reason), and the API's way in
(``/``, ``/viewer``, ``/healthz``)."""

from __future__ import annotations

import json
import stat
import time

import pytest
from fastapi.testclient import TestClient

from app.cli.serve import (
    exposure_refusal,
    is_loopback,
    main_serve,
    tokens_from_file,
    viewer_callbacks,
)
from app.server.factory import create_app
from app.session.manager import SessionManager
from app.session.protocol import SpeedControl
from app.session.tour_sources import local_source
from app.settings import Settings
from core.errors import SemanticMapsError
from frontend import ViewerCallbacks
from frontend.access import COOKIE

TOKENS = {"guide_token": "g" * 24, "reviewer_token": "r" * 24}


@pytest.fixture(autouse=True)
def own_data_dir(tmp_path, monkeypatch):
    """Journals go to this test's folder, not the user's data folder (nor restore from it)."""
    monkeypatch.setenv("SEMANTIC_MAPS_DATA_DIR", str(tmp_path / "data"))
    for name in ("SEMANTIC_MAPS_GUIDE_TOKEN", "SEMANTIC_MAPS_REVIEWER_TOKEN"):
        monkeypatch.delenv(name, raising=False)


@pytest.mark.parametrize(
    ("host", "loopback"),
    [
        ("127.0.0.1", True),
        ("localhost", True),
        ("::1", True),
        ("0.0.0.0", False),
        ("192.168.1.5", False),
        ("example.org", False),
    ],
)
def test_loopback_hosts(host, loopback):
    assert is_loopback(host) is loopback


def test_an_open_door_needs_tokens_or_the_insecure_flag(capsys):
    exposed = Settings(host="0.0.0.0")
    assert "--insecure-demo" in exposure_refusal(exposed, insecure_demo=False)
    assert exposure_refusal(exposed, insecure_demo=True) is None
    assert exposure_refusal(Settings(host="0.0.0.0", **TOKENS), insecure_demo=False) is None
    assert exposure_refusal(Settings(), insecure_demo=False) is None  # loopback
    assert main_serve(host="0.0.0.0") == 2
    assert "no tokens are set" in capsys.readouterr().out


def test_tokens_are_made_once_and_kept_private(tmp_path, capsys):
    path = tmp_path / "data" / "tokens.json"
    made = tokens_from_file(path)
    printed = capsys.readouterr().out
    assert made["guide_token"] in printed and made["reviewer_token"] in printed
    assert made["guide_token"] != made["reviewer_token"] and len(made["guide_token"]) >= 30
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert tokens_from_file(path) == made
    again = capsys.readouterr().out
    assert str(path) in again and made["guide_token"] not in again  # shown once only
    path.write_text(json.dumps({"guide": "short"}))
    with pytest.raises(SemanticMapsError, match="needs a 'guide' and a 'reviewer' token"):
        tokens_from_file(path)


@pytest.fixture()
def manager(tmp_path):
    settings = Settings(particles=1)
    manager = SessionManager(settings)
    yield manager
    manager.close()


def _wait(predicate, timeout_s: float = 30.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def test_viewer_commands_are_clamped_and_refused_with_a_reason(manager):
    session = manager.create(local_source("corridors", Settings.tours_dir()))
    callbacks = viewer_callbacks(manager, ViewerCallbacks)
    assert _wait(lambda: session.info().state == "paused")
    callbacks.on_speed(session.id, 1e-300)
    assert _wait(lambda: session.info().speed == 0.25)
    callbacks.on_speed(session.id, 1e9)
    assert _wait(lambda: session.info().speed == 16.0)
    with pytest.raises(SemanticMapsError, match="too long"):
        callbacks.on_utterance(session.id, "x" * 501)
    with pytest.raises(SemanticMapsError, match="no session"):
        callbacks.on_play("nope")
    assert callbacks.live_sessions() == [session.id]
    assert callbacks.session_info(session.id).id == session.id
    assert callbacks.session_info("nope") is None


def _client(**settings) -> TestClient:
    return TestClient(create_app(Settings(viser_port=8123, **settings)), follow_redirects=False)


def test_the_way_in_without_tokens():
    with _client() as client:
        assert client.get("/").headers["location"] == "/viewer"
        assert client.get("/healthz").json() == {"status": "ok"}
        assert client.get("/viewer").headers["location"] == "http://testserver:8123/"


def test_the_way_in_with_tokens():
    with _client(**TOKENS) as client:
        page = client.get("/viewer")
        assert page.status_code == 200 and 'name="token"' in page.text
        assert client.post("/viewer", content=b"token=wrong").status_code == 401
        foreign = client.post(
            "/viewer", content=b"token=" + b"g" * 24, headers={"Origin": "http://evil.example"}
        )
        assert foreign.status_code == 403 and COOKIE not in foreign.headers.get("set-cookie", "")
        signed = client.post("/viewer", content=b"token=" + b"r" * 24)
        assert signed.status_code == 303
        assert signed.headers["location"] == "http://testserver:8123/"
        cookie = signed.headers["set-cookie"]
        assert f"{COOKIE}={'r' * 24}" in cookie
        assert "HttpOnly" in cookie and "SameSite=strict" in cookie
        assert client.get("/healthz").status_code == 200  # no token needed to be alive


def test_words_after_the_tour_finished_are_refused_with_a_reason(manager, square_tour):
    session = manager.create(local_source(str(square_tour), Settings.tours_dir()), play=True)
    session.control(SpeedControl(factor="max")).result(timeout=30)
    assert _wait(lambda: session.info().state == "finished")
    callbacks = viewer_callbacks(manager, ViewerCallbacks)
    with pytest.raises(SemanticMapsError, match="the tour has finished"):
        callbacks.on_utterance(session.id, "this is the gym")


def test_the_viewers_length_limit_is_within_the_sessions():
    from app.session import limits
    from frontend.callbacks import MAX_UTTERANCE_CHARS

    assert 100 <= MAX_UTTERANCE_CHARS <= limits.MAX_UTTERANCE_CHARS

"""Session lifecycle: ended sessions give their slot up and are reaped with their files, a
failure anywhere ends one session only, and the server's own session cannot be deleted."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.session.errors import SessionForbidden, SessionLimit, SessionNotFound
from app.session.manager import SessionManager
from app.session.protocol import FinishControl, StepControl
from app.session.tour_sources import live_source, sample_source
from app.settings import Settings
from core.tours.format import TourHeader
from tests.server.conftest import stata_lines

TIMEOUT_S = 60


def live(manager: SessionManager):
    header, _ = stata_lines(0)
    return manager.create(live_source(TourHeader.model_validate(header)))


def settled(session, state: str) -> None:
    for _ in range(400):
        if session.info().state == state:
            return
        time.sleep(0.02)
    raise AssertionError(session.info())


def test_finished_and_failed_sessions_give_their_slot_up(tmp_path: Path) -> None:
    manager = SessionManager(Settings(particles=1, data_dir=tmp_path, max_sessions=2))
    try:
        first, second = live(manager), live(manager)
        with pytest.raises(SessionLimit, match="at most 2 sessions"):
            live(manager)
        first.control(FinishControl()).result(TIMEOUT_S)
        second.submit("feed", None)  # a bug anywhere in a session: it fails, alone
        settled(second, "failed")
        assert "AttributeError" in (second.info().error or "")
        third = live(manager)  # takes the finished session's slot (the older one)
        assert [s.id for s in manager.list()] == [second.id, third.id]
        fourth = live(manager)  # and the failed one's
        assert [s.id for s in manager.list()] == [third.id, fourth.id]
        assert not (tmp_path / "sessions" / first.id).exists()
    finally:
        manager.close()


def test_ended_sessions_are_reaped_after_their_ttl(tmp_path: Path) -> None:
    settings = Settings(particles=1, data_dir=tmp_path, finished_ttl_s=0.2, idle_ttl_s=30)
    manager = SessionManager(settings)
    try:
        ended, busy = live(manager), live(manager)
        ended.control(FinishControl()).result(TIMEOUT_S)
        time.sleep(0.3)
        manager.reap()
        assert [s.id for s in manager.list()] == [busy.id]
        assert not (tmp_path / "sessions" / ended.id).exists()
        assert (tmp_path / "sessions" / busy.id / "journal.jsonl").exists()
    finally:
        manager.close()


def test_the_servers_own_session_is_neither_journaled_nor_deletable(tmp_path: Path) -> None:
    settings = Settings(particles=1, data_dir=tmp_path, guide_token="g", reviewer_token="r")
    made = []

    def start(manager: SessionManager) -> None:
        made.append(manager.create(sample_source("stata_floor1", settings.tours_dir())))

    with TestClient(create_app(settings, on_start=start)) as client:
        own = made[0].id
        made[0].control(StepControl()).result(TIMEOUT_S)
        guide = {"Authorization": "Bearer g"}
        response = client.delete(f"/api/sessions/{own}", headers=guide)
        assert response.status_code == 403 and response.json()["code"] == "forbidden"
        assert "the server's own" in response.json()["detail"]
        assert client.get(f"/api/sessions/{own}", headers=guide).status_code == 200
        assert not (tmp_path / "sessions" / own).exists()
        with pytest.raises(SessionForbidden):
            client.app.state.manager.delete(own)  # type: ignore[attr-defined]
        with pytest.raises(SessionNotFound):
            client.app.state.manager.delete("nope")  # type: ignore[attr-defined]


def test_an_open_demo_may_delete_the_servers_own_session(tmp_path: Path) -> None:
    settings = Settings(particles=1, data_dir=tmp_path)

    def start(manager: SessionManager) -> None:
        manager.create(sample_source("stata_floor1", settings.tours_dir()))

    with TestClient(create_app(settings, on_start=start)) as client:
        (own,) = client.get("/api/sessions").json()
        assert client.delete(f"/api/sessions/{own['id']}").status_code == 204
        assert client.get("/api/sessions").json() == []

"""Undo of the guide's last utterance: the node's labels are as if it was never said, the
events say what was undone, and a restored session undoes it again at the same point."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import pytest

from app.session.errors import SessionConflict
from app.session.manager import SessionManager
from app.session.protocol import FinishControl, SeekControl, StepControl, UtteranceInput
from app.session.session import Session
from app.session.tour_sources import live_source, sample_source
from app.settings import Settings
from core.tours.format import MESSAGE_ADAPTER, TourHeader
from tests.server.conftest import stata_lines

TIMEOUT_S = 120
HEADER, LINES = stata_lines(400)


def settings(folder: Path) -> Settings:
    return Settings(particles=2, data_dir=folder)  # the default snapshot interval


def stream(session: Session, lines: list[str], say: dict[int, str] | None = None) -> None:
    """Feed ``lines``, a typed utterance ``say[k]`` after line k, and wait for them all."""
    futures = []
    for k, line in enumerate(lines):
        futures.append(session.accept_input(MESSAGE_ADAPTER.validate_json(line)))
        if say and k in say:
            futures.append(session.accept_input(UtteranceInput(text=say[k])))
    for future in futures:
        future.result(TIMEOUT_S)


def kitchen_counts(session: Session) -> list[float]:
    snapshot = session.published.snapshot
    return [n.label_counts.get("kitchen", 0.0) for p in snapshot.particles for n in p.nodes]


def snapshot_json(session: Session) -> str:
    return json.dumps(session.published.snapshot.to_dict(), sort_keys=True)


def collect(session: Session, action) -> list:
    """The events ``action()`` (blocking) makes, as the hub hands them to a subscriber."""

    async def watch() -> list:
        queue = session.hub.subscribe(asyncio.get_running_loop())
        await asyncio.to_thread(action)
        await asyncio.sleep(0.2)
        return [queue.get_nowait() for _ in range(queue.qsize())]

    return asyncio.run(watch())


@pytest.fixture
def manager(tmp_path: Path):
    manager = SessionManager(settings(tmp_path / "a"))
    yield manager
    manager.close()


def test_undo_takes_the_label_back_and_says_so(manager: SessionManager) -> None:
    session = manager.create(live_source(TourHeader.model_validate(HEADER)))
    stream(session, LINES[:200], say={120: "This is the kitchen"})
    assert max(kitchen_counts(session)) == 1.0
    events = collect(session, lambda: session.undo_last_utterance().result(TIMEOUT_S))
    (undone,) = [e for e in events if e.type == "utterance"]
    assert undone.status == "undone" and undone.text == "This is the kitchen"
    assert undone.node is not None and "kitchen" in undone.detail
    assert any(e.type == "labels_changed" for e in events)
    assert max(kitchen_counts(session)) == 0.0
    said = [json.loads(line)["text"] for line in LINES[:200] if '"utterance"' in line]
    for text in reversed(said):  # the stream's own words are the guide's too, newest first
        events = collect(session, lambda: session.undo_last_utterance().result(TIMEOUT_S))
        assert [e.text for e in events if e.type == "utterance"] == [text]
    with pytest.raises(SessionConflict, match="nothing to undo"):
        session.undo_last_utterance().result(TIMEOUT_S)


def test_undo_and_restart_give_the_map_of_a_run_without_the_words(tmp_path: Path) -> None:
    header = TourHeader.model_validate(HEADER)
    first = SessionManager(settings(tmp_path / "a"))
    before = first.create(live_source(header))
    stream(before, LINES[:200], say={60: "This is the gym", 120: "This is the kitchen"})
    before.undo_last_utterance().result(TIMEOUT_S)
    first.close()

    second = SessionManager(settings(tmp_path / "a"))
    (after,) = second.restore()
    stream(after, LINES[200:])
    after.control(FinishControl()).result(TIMEOUT_S)

    whole = SessionManager(settings(tmp_path / "b"))
    straight = whole.create(live_source(header))
    stream(straight, LINES[:200], say={60: "This is the gym", 120: "This is the kitchen"})
    straight.undo_last_utterance().result(TIMEOUT_S)
    stream(straight, LINES[200:])
    straight.control(FinishControl()).result(TIMEOUT_S)
    try:
        assert max(kitchen_counts(after)) == 0.0
        gym = [n.label_counts.get("gym", 0.0) for n in after.published.snapshot.top.nodes]
        assert max(gym) == 1.0  # the earlier words stay
        assert snapshot_json(after) == snapshot_json(straight)
    finally:
        second.close()
        whole.close()


def test_undo_in_a_replay_survives_seeking_back(manager: SessionManager) -> None:
    session = manager.create(sample_source("stata_floor1", manager.settings.tours_dir()))
    session.control(StepControl(nodes=4)).result(TIMEOUT_S)
    session.accept_input(UtteranceInput(text="This is the kitchen")).result(TIMEOUT_S)
    session.control(StepControl(nodes=4)).result(TIMEOUT_S)
    assert max(kitchen_counts(session)) == 1.0
    session.undo_last_utterance().result(TIMEOUT_S)
    session.control(SeekControl(node=1)).result(TIMEOUT_S)  # a re-run: the words stay out
    session.control(StepControl(nodes=8)).result(TIMEOUT_S)
    assert max(kitchen_counts(session)) == 0.0


def test_undo_of_words_a_seek_put_ahead_again(manager: SessionManager) -> None:
    session = manager.create(sample_source("stata_floor1", manager.settings.tours_dir()))
    session.control(StepControl(nodes=4)).result(TIMEOUT_S)
    session.accept_input(UtteranceInput(text="This is the kitchen")).result(TIMEOUT_S)
    session.control(StepControl(nodes=4)).result(TIMEOUT_S)
    session.control(SeekControl(node=1)).result(TIMEOUT_S)  # the words are ahead again
    events = collect(session, lambda: session.undo_last_utterance().result(TIMEOUT_S))
    (undone,) = [e for e in events if e.type == "utterance"]
    assert undone.node is None and "before it was heard" in undone.detail
    session.control(StepControl(nodes=8)).result(TIMEOUT_S)
    assert max(kitchen_counts(session)) == 0.0

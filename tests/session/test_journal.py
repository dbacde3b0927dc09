"""The journal: append-only records with checksums, a torn tail dropped; a restart re-feeds
it and the session ends where it was, with the same snapshot as a run never interrupted."""

from __future__ import annotations

import json
import time
from pathlib import Path

from app.session.journal import Journal, read_records
from app.session.manager import SessionManager
from app.session.protocol import FinishControl, SeekControl, StepControl, UtteranceInput
from app.session.session import Session
from app.session.tour_sources import live_source, sample_source
from app.settings import Settings
from core.tours.format import MESSAGE_ADAPTER, TourHeader, UtteranceMessage
from tests.server.conftest import stata_lines

TIMEOUT_S = 120
HEADER, LINES = stata_lines(500)


def settings(folder: Path) -> Settings:
    return Settings(particles=2, data_dir=folder, snapshot_interval_s=0)


def stream(session: Session, lines: list[str], say_at: int | None = None) -> None:
    """Feed ``lines`` (a typed utterance after line ``say_at``) and wait until all are in."""
    futures = []
    for k, line in enumerate(lines):
        futures.append(session.accept_input(MESSAGE_ADAPTER.validate_json(line)))
        if k == say_at:
            futures.append(session.accept_input(UtteranceInput(text="This is the gym")))
    for future in futures:
        future.result(TIMEOUT_S)


def snapshot_json(session: Session) -> str:
    return json.dumps(session.published.snapshot.to_dict(), sort_keys=True)


def test_records_are_read_back_and_a_torn_tail_is_dropped(tmp_path: Path) -> None:
    path = tmp_path / "j" / "journal.jsonl"
    journal = Journal(path, fsync_s=0)
    for k in range(3):
        journal.append("feed", index=k, message={"t": k})
    journal.close()
    with path.open("ab") as file:
        file.write(b'1234abcd {"seq":3,"kind":"feed"')  # a crash mid-write: no newline
    records, good = read_records(path)
    assert [r["seq"] for r in records] == [0, 1, 2] and good < path.stat().st_size
    again = Journal(path)  # cuts the torn tail off, then appends after the good records
    again.append("control", index=3, control={"type": "finish"})
    again.close()
    records, good = read_records(path)
    assert [(r["seq"], r["kind"]) for r in records][-2:] == [(2, "feed"), (3, "control")]
    assert good == path.stat().st_size
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join([*lines[:2], lines[2].replace(b'"t":2', b'"t":9'), *lines[3:]]))
    assert [r["seq"] for r in read_records(path)[0]] == [0, 1]  # a bad checksum ends it


def test_a_restarted_live_session_maps_as_if_never_stopped(tmp_path: Path) -> None:
    header = TourHeader.model_validate(HEADER)
    first = SessionManager(settings(tmp_path / "a"))
    before = first.create(live_source(header))
    stream(before, LINES[:250], say_at=120)
    first.close()  # the journal stays

    second = SessionManager(settings(tmp_path / "a"))
    (after,) = second.restore()
    assert after.id == before.id
    stream(after, LINES[250:])
    after.control(FinishControl()).result(TIMEOUT_S)

    whole = SessionManager(settings(tmp_path / "b"))
    straight = whole.create(live_source(header))
    stream(straight, LINES, say_at=120)
    straight.control(FinishControl()).result(TIMEOUT_S)
    try:
        assert after.info().model_copy(update={"id": "x"}) == straight.info().model_copy(
            update={"id": "x"}
        )
        assert after.info().state == "finished" and after.info().message_index == 501
        assert snapshot_json(after) == snapshot_json(straight)
        assert "gym" in after.published.snapshot.vocabulary
    finally:
        second.close()
        whole.close()


def test_a_restored_replay_repeats_its_controls_and_utterances(tmp_path: Path) -> None:
    tours = Settings.tours_dir()
    first = SessionManager(settings(tmp_path))
    replay = first.create(sample_source("stata_floor1", tours))
    replay.control(StepControl(nodes=6)).result(TIMEOUT_S)
    replay.accept_input(UtteranceMessage(t=0.0, text="This is the kitchen")).result(TIMEOUT_S)
    replay.control(SeekControl(node=2)).result(TIMEOUT_S)
    replay.accept_input(UtteranceInput(text="This is the lab")).result(TIMEOUT_S)
    replay.control(StepControl(nodes=3)).result(TIMEOUT_S)
    expected_info, expected = replay.info(), snapshot_json(replay)
    first.close()
    with (tmp_path / "sessions" / replay.id / "journal.jsonl").open("ab") as file:
        file.write(b"0badc0de {")  # and a torn tail

    second = SessionManager(settings(tmp_path))
    (restored,) = second.restore()
    try:
        for _ in range(TIMEOUT_S * 10):
            if restored.info().message_index == expected_info.message_index:
                break
            time.sleep(0.1)
        restored.query(lambda driver: None).result(TIMEOUT_S)  # the re-feed is done
        assert restored.info() == expected_info
        assert snapshot_json(restored) == expected
        vocabulary = restored.published.snapshot.vocabulary
        assert "lab" in vocabulary  # heard after the seek, at node 2
        assert "kitchen" not in vocabulary  # said at node 6, which the map has not reached again
    finally:
        second.close()


def test_a_journal_whose_source_is_gone_is_skipped_and_stray_uploads_go(
    tmp_path: Path, square_tour: Path
) -> None:
    from app.session.tour_sources import upload_source

    first = SessionManager(settings(tmp_path))
    kept = first.upload_path()
    kept.write_bytes(square_tour.read_bytes())
    session = first.create(upload_source(kept, "square"))
    stray = first.upload_path()
    stray.write_bytes(b"left by a crash")
    gone = first.create(live_source(TourHeader.model_validate(HEADER)))
    first.close()
    journal = tmp_path / "sessions" / gone.id / "journal.jsonl"
    journal.write_bytes(b"")  # nothing to restore from

    second = SessionManager(settings(tmp_path))
    try:
        assert [s.id for s in second.restore()] == [session.id]
        assert kept.exists() and not stray.exists()
    finally:
        second.close()


def test_a_graceful_shutdown_applies_and_journals_the_backlog(tmp_path: Path) -> None:
    first = SessionManager(settings(tmp_path))
    session = first.create(live_source(TourHeader.model_validate(HEADER)))
    for line in LINES[:300]:  # queued, not waited for
        session.accept_input(MESSAGE_ADAPTER.validate_json(line))
    first.close()
    assert session.info().message_index == 300
    second = SessionManager(settings(tmp_path))
    try:
        (restored,) = second.restore()
        restored.query(lambda driver: None).result(TIMEOUT_S)
        assert restored.info().message_index == 300
    finally:
        second.close()

"""Restoring a session from its journal: the same source, config and seed, the same records
re-fed in order, so the engines end where they were (identical snapshots).

A record carries the message index the worker had reached when it applied it; before
applying one, a replay is fed up to that index, which stands in for the wall-clock pacing
that moved it there. Records the session refused the first time are refused again, quietly.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import TypeAdapter

from app.session.driver import ReplayDriver
from app.session.journal import NULL_JOURNAL
from app.session.protocol import Control, CreateSession, SessionState
from app.session.tour_sources import TourSource, live_source, sample_source, upload_source
from core.config import MODES, Mode
from core.errors import SemanticMapsError
from core.tours.format import MESSAGE_ADAPTER, TourHeader

log = logging.getLogger(__name__)
CONTROL_ADAPTER: TypeAdapter[Control] = TypeAdapter(Control)


@dataclass(frozen=True)
class Making:
    """How a session was made: the journal's first record."""

    id: str
    source: TourSource
    particles: int
    seed: int
    speed: float | str
    play: bool
    baseline: bool
    mode: Mode = "semantic"  # journals from before the labels-only run had no mode


def making_record(session_id: str, source: TourSource, options: dict[str, Any]) -> dict:
    """The fields of a journal's first record for a session on ``source``."""
    kept = {
        "kind": source.kind,
        "name": source.name,
        "header": source.header.model_dump(mode="json") if source.kind == "live" else None,
        "path": str(source.path) if source.kind == "upload" else None,
    }
    return {"id": session_id, "source": kept, **options}


def making_of(record: dict, tours_dir: Path) -> Making:
    """The session a first record describes; SemanticMapsError if its source is gone."""
    source, kind = record["source"], record["source"]["kind"]
    options = CreateSession.model_validate({"tour": "x", "speed": record["speed"]})
    mode = record.get("mode", "semantic")
    if mode not in MODES:
        raise SemanticMapsError(f"the journal names no run {mode!r}")
    if kind == "live":
        tour = live_source(TourHeader.model_validate(source["header"]))
    elif kind == "sample":
        tour = sample_source(source["name"], tours_dir)
    else:
        tour = upload_source(Path(source["path"]), source["name"])
    return Making(
        record["id"],
        tour,
        int(record["particles"]),
        int(record["seed"]),
        options.speed,
        bool(record["play"]),
        bool(record["baseline"]),
        mode,
    )


def refeed(driver: ReplayDriver, records: list[dict]) -> None:
    """Build the driver's engines and apply the journal's records (after the first).

    The driver publishes while it re-feeds, at other times than the first run did; that is
    harmless: taking a snapshot leaves the engine's state alone (``core.mapping.snapshot``
    reads the marginals without touching the pose graphs' cache), so the map is the same."""
    journal, driver.journal = driver.journal, NULL_JOURNAL
    try:
        driver.build()
        for record in records[1:]:
            driver.catch_up(int(record["index"]))
            _apply(driver, record)
    finally:
        driver.journal = journal
    driver.publish(force=True)
    driver.publisher.state_event(reset=True)


def _apply(driver: ReplayDriver, record: dict) -> None:
    try:
        if record["kind"] == "feed":
            driver.handle("feed", MESSAGE_ADAPTER.validate_python(record["message"]))
        elif record["kind"] == "control":
            driver.handle("control", CONTROL_ADAPTER.validate_python(record["control"]))
        elif record["kind"] == "state":
            _restore_state(driver, record["state"])
    except SemanticMapsError as error:  # refused the first time too
        log.debug("journal record %s refused again: %s", record["seq"], error)


def _restore_state(driver: ReplayDriver, state: SessionState) -> None:
    if state == "finished" and driver.state != "finished":
        driver.handle("control", CONTROL_ADAPTER.validate_python({"type": "finish"}))
    elif state in ("playing", "paused", "live"):
        driver.state = state


def clock_of(records: list[dict]) -> tuple[float | None, bool, int]:
    """The latest message time a session took, whether it was finished, and the highest
    input sequence number its senders used (-1: none)."""
    times = [r["message"]["t"] for r in records if r["kind"] == "feed"]
    finished = any(r["kind"] == "state" and r["state"] == "finished" for r in records)
    numbers = [r.get("input_seq") for r in records if r["kind"] in ("feed", "control")]
    last_seq = max((n for n in numbers if isinstance(n, int)), default=-1)
    return (max(times) if times else None), finished, last_seq

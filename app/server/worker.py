"""The event loop's side of a session's worker thread: hand it a command or a query, then
await the answer, at most ``command_timeout_s``.

The worker owns the engines; routes never touch them on the event loop. Enqueueing can
block on a full queue, so it runs in the thread pool.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

from fastapi.concurrency import run_in_threadpool

from app.session.driver import ReplayDriver
from app.session.errors import SessionConflict
from app.session.protocol import Control
from app.session.session import Session
from app.settings import Settings
from core.config import Mode
from core.mapping.engine import Engine
from core.mapping.snapshot import Snapshot


async def answer(future: Future, settings: Settings) -> Any:
    """The worker's result; TimeoutError after the command timeout."""
    return await asyncio.wait_for(asyncio.wrap_future(future), settings.command_timeout_s)


async def control(
    session: Session, command: Control, settings: Settings, input_seq: int | None = None
) -> Any:
    """Run a control command on the session's worker; the session's info after it (or
    ``DUPLICATE`` if the sender sent ``input_seq`` before)."""
    future = await run_in_threadpool(session.control, command, input_seq)
    return await answer(future, settings)


async def query(
    session: Session, mode: Mode, fn: Callable[[Engine, ReplayDriver], Any], settings: Settings
) -> Any:
    """``fn(engine, driver)`` on the worker thread, with the engine of ``mode``."""
    future = await run_in_threadpool(session.query, lambda d: fn(engine_of(d, mode), d))
    return await answer(future, settings)


def engine_of(driver: ReplayDriver, mode: Mode) -> Engine:
    """The driver's engine of the run ``mode``: its own (semantic, labels or baseline, as
    the session was made) or the baseline beside it; SessionConflict if it runs no such."""
    engine = (
        driver.engine
        if mode == driver.config.mode
        else (driver.baseline if mode == "baseline" else None)
    )
    if engine is None:
        raise SessionConflict(f"this session has no {mode} run ({_runs(driver.config.mode)})")
    return engine


def published(session: Session, mode: Mode) -> Snapshot:
    """The session's latest published snapshot of ``mode`` (read on the event loop)."""
    current, own = session.published, session.config.mode
    snapshot = (
        current.snapshot if mode == own else (current.baseline if mode == "baseline" else None)
    )
    if snapshot is None:
        raise SessionConflict(f"this session has no {mode} run ({_runs(own)})")
    return snapshot


def _runs(own: Mode) -> str:
    return f"its run is {own}" + ("" if own == "baseline" else ", maybe with the baseline")

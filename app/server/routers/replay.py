"""``/api/sessions/{id}/replay/*``: play, pause, step, seek and pace a replay (guides only).

Each command runs on the session's worker; the answer is the session's info after it.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.server import worker
from app.server.auth import GuideOnly, SessionDep, SettingsDep
from app.server.errors import WRITE
from app.session.decoding import control_from
from app.session.protocol import (
    PauseControl,
    PlayControl,
    SeekControl,
    SessionInfo,
    SpeedControl,
    StepControl,
)

router = APIRouter(
    prefix="/api/sessions/{session_id}/replay",
    tags=["replay"],
    dependencies=[GuideOnly],
    responses=WRITE,
)


@router.post("/play")
async def play(session: SessionDep, settings: SettingsDep) -> SessionInfo:
    return await worker.control(session, PlayControl(), settings)


@router.post("/pause")
async def pause(session: SessionDep, settings: SettingsDep) -> SessionInfo:
    return await worker.control(session, PauseControl(), settings)


@router.post("/step")
async def step(
    session: SessionDep,
    settings: SettingsDep,
    nodes: Annotated[int, Query(ge=1, le=100_000)] = 1,
) -> SessionInfo:
    """Pause, then map until ``nodes`` more nodes are in the map."""
    return await worker.control(session, StepControl(nodes=nodes), settings)


@router.post("/seek")
async def seek(
    session: SessionDep, settings: SettingsDep, node: int | None = None, t: float | None = None
) -> SessionInfo:
    """Go to node index ``node`` or tour time ``t`` (re-runs from the start if behind)."""
    return await worker.control(session, control_from(SeekControl, node=node, t=t), settings)


@router.post("/speed")
async def speed(session: SessionDep, settings: SettingsDep, factor: str) -> SessionInfo:
    """Message time x ``factor`` (0.1 to 100); 0 or ``max``: as fast as possible."""
    return await worker.control(session, control_from(SpeedControl, factor=factor), settings)

"""``/api/sessions``: create (a sample tour, a live header, an upload), list, get, delete."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool

from app.server.auth import GuideOnly, ManagerDep, ReviewerOrGuide, SessionDep, SettingsDep
from app.session.protocol import CreateSession, SessionInfo
from app.session.tour_sources import (
    live_source,
    sample_source,
    save_upload,
    upload_name,
    upload_source,
)
from core.errors import SemanticMapsError

# the upload is read as a stream, so FastAPI cannot describe its body by itself
UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {"application/octet-stream": {"schema": {"type": "string", "format": "binary"}}},
    }
}

router = APIRouter(prefix="/api/sessions", tags=["sessions"])


@router.post("", status_code=201, dependencies=[GuideOnly])
async def create_session(
    body: CreateSession, manager: ManagerDep, settings: SettingsDep
) -> SessionInfo:
    """Replay a sample tour (``tour``) or map live input (``header``)."""
    source = (
        live_source(body.header)
        if body.header is not None
        else await run_in_threadpool(sample_source, body.tour, settings.tours_dir())
    )
    created = manager.create(
        source, body.particles, body.seed, body.speed, body.play, body.baseline
    )
    return created.info()


@router.post("/upload", status_code=201, dependencies=[GuideOnly], openapi_extra=UPLOAD_BODY)
async def upload_session(
    request: Request,
    manager: ManagerDep,
    settings: SettingsDep,
    name: str | None = None,
    particles: Annotated[int | None, Query(ge=1, le=1000)] = None,
    seed: int | None = None,
    play: bool = False,
) -> SessionInfo:
    """A tour file as the raw body (gzip or not); every line is checked first."""
    shown = upload_name(name)
    path = await save_upload(request.stream(), manager.upload_path(), settings.max_upload_bytes)
    try:
        source = await run_in_threadpool(upload_source, path, shown)
    except SemanticMapsError:
        path.unlink(missing_ok=True)
        raise
    return manager.create(source, particles, seed, play=play).info()


@router.get("", dependencies=[ReviewerOrGuide])
async def list_sessions(manager: ManagerDep) -> list[SessionInfo]:
    return [s.info() for s in manager.list()]


@router.get("/{session_id}", dependencies=[ReviewerOrGuide])
async def get_session(session: SessionDep) -> SessionInfo:
    return session.info()


@router.delete("/{session_id}", status_code=204, dependencies=[GuideOnly])
async def delete_session(session_id: str, manager: ManagerDep) -> Response:
    await run_in_threadpool(manager.delete, session_id)
    return Response(status_code=204)

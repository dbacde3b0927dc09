"""``/api/sessions``: create (a sample tour, a live header, an upload), list, get, delete.

A slot is checked before an upload is read; a refused upload leaves no file behind. A JSON
body is read as a stream and refused (413) once it passes ``max_message_bytes``, before it
is parsed; nesting too deep for the decoder is a 400.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Coroutine
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.routing import APIRoute

from app.server import worker
from app.server.auth import GuideOnly, ManagerDep, ReviewerOrGuide, SessionDep, SettingsDep
from app.server.errors import READ, WRITE, responses
from app.session.limits import check_header
from app.session.protocol import CreateSession, SessionInfo
from app.session.tour_sources import (
    live_source,
    sample_source,
    save_upload,
    upload_name,
    upload_source,
)
from app.session.upload_bounds import UploadBounds
from core.config import Mode

# the upload is read as a stream, so FastAPI cannot describe its body by itself
UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {"application/octet-stream": {"schema": {"type": "string", "format": "binary"}}},
    }
}


class BoundedRequest(Request):
    """A request whose JSON body is read at most ``max_message_bytes`` at a time."""

    async def body(self) -> bytes:
        if not hasattr(self, "_body"):
            limit = self.app.state.settings.max_message_bytes
            declared = self.headers.get("content-length", "")
            if declared.isdigit() and int(declared) > limit:
                raise HTTPException(413, f"the body exceeds the limit of {limit} bytes")
            chunks, size = [], 0
            async for chunk in self.stream():
                size += len(chunk)
                if size > limit:
                    raise HTTPException(413, f"the body exceeds the limit of {limit} bytes")
                chunks.append(chunk)
            self._body = b"".join(chunks)
        return self._body

    async def json(self) -> Any:
        if not hasattr(self, "_json"):
            try:
                self._json = json.loads(await self.body())
            except RecursionError:  # Python's decoder recurses per level: a refusal, no crash
                raise HTTPException(400, "the JSON body is nested too deep") from None
        return self._json


class BoundedBodyRoute(APIRoute):
    """Routes whose body FastAPI reads through a ``BoundedRequest``."""

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def bounded(request: Request) -> Response:
            return await handler(BoundedRequest(request.scope, request.receive))

        return bounded


router = APIRouter(prefix="/api/sessions", tags=["sessions"], route_class=BoundedBodyRoute)


CREATED = responses(400, 401, 403, 404, 413, 422, 429, 503)  # 400: a body that is not JSON


@router.post("", status_code=201, dependencies=[GuideOnly], responses=CREATED)
async def create_session(
    body: CreateSession, manager: ManagerDep, settings: SettingsDep
) -> SessionInfo:
    """Replay a sample tour (``tour``) or map live input (``header``)."""
    if body.header is not None:
        check_header(body.header)
    manager.check_capacity()
    source = (
        live_source(body.header)
        if body.header is not None
        else await run_in_threadpool(sample_source, str(body.tour), settings.tours_dir())
    )
    created = await run_in_threadpool(
        manager.create,
        source,
        body.particles,
        body.seed,
        body.speed,
        body.play,
        body.baseline,
        body.mode,
    )
    return created.info()


@router.post(
    "/upload",
    status_code=201,
    dependencies=[GuideOnly],
    openapi_extra=UPLOAD_BODY,
    responses=CREATED,
)
async def upload_session(
    request: Request,
    manager: ManagerDep,
    settings: SettingsDep,
    name: str | None = None,
    particles: Annotated[int | None, Query(ge=1, le=1000)] = None,
    seed: int | None = None,
    play: bool = False,
    mode: Mode = "semantic",
    baseline: bool = True,
) -> SessionInfo:
    """A tour file as the raw body (gzip or not); its size once decompressed and every line
    are checked first. ``mode``: the session's run (semantic, labels, baseline);
    ``baseline``: the baseline run beside it."""
    shown = upload_name(name)
    manager.check_capacity()  # before a byte is read
    path = await save_upload(request.stream(), manager.upload_path(), settings.max_upload_bytes)
    try:
        source = await run_in_threadpool(upload_source, path, shown, UploadBounds.of(settings))
        created = await run_in_threadpool(
            manager.create, source, particles, seed, 1.0, play, baseline, mode
        )
    except BaseException:
        path.unlink(missing_ok=True)
        raise
    return created.info()


@router.get("", dependencies=[ReviewerOrGuide], responses=responses(401, 503))
async def list_sessions(manager: ManagerDep) -> list[SessionInfo]:
    return [s.info() for s in manager.list()]


@router.get("/{session_id}", dependencies=[ReviewerOrGuide], responses=READ)
async def get_session(session: SessionDep) -> SessionInfo:
    return session.info()


@router.delete(
    "/{session_id}",
    status_code=204,
    dependencies=[GuideOnly],
    responses=responses(401, 403, 404, 422, 503),
)
async def delete_session(session_id: str, manager: ManagerDep) -> Response:
    """Stop the session and delete its journal and upload; 403 for the server's own."""
    await run_in_threadpool(manager.delete, session_id)
    return Response(status_code=204)


@router.post("/{session_id}/utterances/undo", dependencies=[GuideOnly], responses=WRITE)
async def undo_utterance(session: SessionDep, settings: SettingsDep) -> SessionInfo:
    """Take back the guide's last utterance not yet undone, in every run: its labels, what
    they propagated, its queued or grounded descriptions (409: nothing left to undo). An
    ``utterance`` event with status ``undone`` says which; the undo is journaled."""
    future = await run_in_threadpool(session.undo_last_utterance)
    return await worker.answer(future, settings)

"""The FastAPI app: ``create_app(settings)``, its lifespan and its error handling.

``create_app`` builds nothing heavy: its lifespan creates the ``SessionManager`` (and stops
every session on shutdown). Project errors become a 4xx with their message. The routes live
in ``app.server.routers`` (one router per resource), their dependencies in
``app.server.auth``. REST is under ``/api`` (see ``/docs``); the websockets under ``/ws``.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager

from fastapi import FastAPI, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse

from app.server import exports
from app.server.routers import maps, replay, sessions, sockets
from app.session.errors import SessionBusy, SessionConflict, SessionLimit, SessionNotFound
from app.session.manager import SessionManager
from app.session.protocol import ProtocolError
from app.session.tour_sources import UploadError, UploadTooLarge
from app.settings import Settings
from core.errors import SemanticMapsError, TourFormatError, UnknownTourError

STATUS = {
    SessionNotFound: 404,
    UnknownTourError: 404,
    exports.UnknownLabel: 404,
    SessionConflict: 409,
    exports.EmptyMap: 409,
    UploadTooLarge: 413,
    TourFormatError: 422,
    ProtocolError: 422,
    UploadError: 422,
    SessionLimit: 429,
    SessionBusy: 503,
}
ROUTERS = (sessions.router, replay.router, maps.router, sockets.router)


def status_of(error: SemanticMapsError) -> int:
    """The HTTP status of a project error: its most specific entry in STATUS, else 400."""
    return next((code for kind, code in STATUS.items() if isinstance(error, kind)), 400)


async def project_error(request: Request, error: SemanticMapsError) -> JSONResponse:
    """A project error as a 4xx whose ``detail`` is the error's message."""
    return JSONResponse({"detail": str(error)}, status_code=status_of(error))


def create_app(
    settings: Settings | None = None, on_start: Callable[[SessionManager], None] | None = None
) -> FastAPI:
    """The server; ``on_start(manager)`` runs once the manager exists (``serve``'s session)."""
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        app.state.manager = SessionManager(settings)
        if on_start is not None:
            on_start(app.state.manager)
        yield
        await run_in_threadpool(app.state.manager.close)

    app = FastAPI(
        title="semantic-maps",
        lifespan=lifespan,
        summary="Semantic maps from narrated robot tours: sessions, replay control, exports",
    )
    app.state.settings = settings
    app.exception_handler(SemanticMapsError)(project_error)
    for router in ROUTERS:
        app.include_router(router)
    return app

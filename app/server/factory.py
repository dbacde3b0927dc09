"""The FastAPI app: ``create_app(settings)``, its lifespan and its error handling.

``create_app`` builds nothing heavy: its lifespan creates the ``SessionManager``, restores
the sessions journaled in the data folder, makes ``serve``'s own session (pinned: not
journaled, not deletable), and stops every session on shutdown (their journals stay). Every
refusal is an ``ErrorBody`` (``app.server.errors``). The routes live in
``app.server.routers`` (one router per resource), their dependencies in
``app.server.auth``. REST is under ``/api`` (see ``/docs`` or ``/redoc``, both served from
packaged assets: no CDN); the websockets under ``/ws``; ``/`` redirects to the viewer.
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.concurrency import run_in_threadpool
from fastapi_offline import FastAPIOffline

from app.server import access_log, errors
from app.server.errors import STATUS, status_of
from app.server.routers import maps, replay, sessions, sockets, speech, viewer
from app.session.manager import SessionManager
from app.settings import Settings

__all__ = ["STATUS", "create_app", "status_of"]
log = logging.getLogger(__name__)
ROUTERS = (sessions.router, replay.router, maps.router, sockets.router)


def create_app(
    settings: Settings | None = None, on_start: Callable[[SessionManager], None] | None = None
) -> FastAPI:
    """The server; ``on_start(manager)`` runs once the manager exists (``serve``'s session)."""
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        manager = app.state.manager = SessionManager(settings)
        restored = await run_in_threadpool(manager.restore)
        if restored:
            log.info("restored %d sessions from %s", len(restored), manager.data_dir)
        if on_start is not None:
            with manager.pinning():
                on_start(manager)
        yield
        await run_in_threadpool(manager.close)

    # Swagger UI and ReDoc from fastapi-offline's packaged assets: /docs works without a
    # network (FastAPI's own pages load them from a CDN).
    app = FastAPIOffline(
        title="semantic-maps",
        lifespan=lifespan,
        summary="Semantic maps from narrated robot tours: sessions, replay control, exports",
    )
    app.state.settings = settings
    errors.install(app)
    access_log.install()
    for router in ROUTERS:
        app.include_router(router)
    app.include_router(speech.router)  # /guide (the microphone page), /ws/sessions/{id}/speech
    app.include_router(viewer.router)  # /, /viewer (sign-in into the viser viewer), /healthz
    return app

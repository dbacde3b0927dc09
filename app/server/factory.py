"""The FastAPI server: sessions over REST (``/api``, see ``/docs``) and two websockets.

``create_app(settings)`` builds nothing heavy: its lifespan creates the ``SessionManager``
(and stops every session on shutdown). Project errors become a 4xx with their message.
``/ws/sessions/{id}/input`` takes the guide's input (``app.session.protocol``); a bad message gets
an ``error`` event on that socket, which stays open. ``/ws/sessions/{id}/events`` streams
the session's typed events to guides and reviewers.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from concurrent.futures import Future
from contextlib import asynccontextmanager
from typing import Annotated, Any, Literal

from fastapi import Depends, FastAPI, HTTPException, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, PlainTextResponse, Response

from app.server import exports
from app.server.websockets import websocket_routes
from app.session.protocol import (
    Control,
    CreateSession,
    PauseControl,
    PlayControl,
    ProtocolError,
    SeekControl,
    SessionInfo,
    SpeedControl,
    StepControl,
    control_from,
)
from app.session.session import (
    Session,
    SessionBusy,
    SessionConflict,
    SessionLimit,
    SessionManager,
    SessionNotFound,
)
from app.session.tour_sources import (
    UploadError,
    UploadTooLarge,
    live_source,
    local_source,
    sample_source,
    save_upload,
    upload_name,
    upload_source,
)
from app.settings import Role, Settings
from core.errors import SemanticMapsError, TourFormatError, UnknownTourError
from core.tours.format import UtteranceMessage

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
Mode = Literal["semantic", "baseline"]
log = logging.getLogger(__name__)
UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {"application/octet-stream": {"schema": {"type": "string", "format": "binary"}}},
    }
}


def status_of(error: SemanticMapsError) -> int:
    return next((code for kind, code in STATUS.items() if isinstance(error, kind)), 400)


def _require(need: Role) -> Callable[[Request], None]:
    def check(request: Request) -> None:
        settings: Settings = request.app.state.settings
        denied = settings.denial(settings.token_from(request.headers, request.query_params), need)
        if denied:
            raise HTTPException(status_code=denied[0], detail=denied[1])

    return check


Read, Guide = Depends(_require("reviewer")), Depends(_require("guide"))


def _manager(request: Request) -> SessionManager:
    return request.app.state.manager


async def _wait(future: Future, settings: Settings) -> Any:
    return await asyncio.wait_for(asyncio.wrap_future(future), settings.command_timeout_s)


def create_app(
    settings: Settings | None = None, on_start: Callable[[SessionManager], None] | None = None
) -> FastAPI:
    """The server; ``on_start(manager)`` runs once the manager exists (main_serve's session)."""
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        app.state.manager = SessionManager(settings)
        if on_start is not None:
            on_start(app.state.manager)
        yield
        await run_in_threadpool(app.state.manager.close)

    app = FastAPI(
        title="semantic-maps",
        lifespan=lifespan,
        summary=("Semantic maps from narrated robot tours: sessions, replay control, exports"),
    )
    app.state.settings = settings

    @app.exception_handler(SemanticMapsError)
    async def project_error(request: Request, error: SemanticMapsError) -> JSONResponse:
        return JSONResponse({"detail": str(error)}, status_code=status_of(error))

    _rest_routes(app, settings)
    websocket_routes(app, settings)
    return app


def _rest_routes(app: FastAPI, settings: Settings) -> None:
    def session(request: Request, session_id: str) -> Session:
        return _manager(request).get(session_id)

    @app.post("/api/sessions", status_code=201, dependencies=[Guide], tags=["sessions"])
    async def create_session(request: Request, body: CreateSession) -> SessionInfo:
        """Replay a sample tour (``tour``) or map live input (``header``)."""
        source = (
            live_source(body.header)
            if body.header is not None
            else await run_in_threadpool(sample_source, body.tour, settings.tours_dir())
        )
        created = _manager(request).create(
            source, body.particles, body.seed, body.speed, body.play, body.baseline
        )
        return created.info()

    @app.post(
        "/api/sessions/upload",
        status_code=201,
        dependencies=[Guide],
        tags=["sessions"],
        openapi_extra=UPLOAD_BODY,
    )
    async def upload_session(
        request: Request,
        name: str | None = None,
        particles: Annotated[int | None, Query(ge=1, le=1000)] = None,
        seed: int | None = None,
        play: bool = False,
    ) -> SessionInfo:
        """A tour file as the raw body (gzip or not); every line is checked first."""
        shown = upload_name(name)
        path = await save_upload(
            request.stream(), _manager(request).upload_path(), settings.max_upload_bytes
        )
        try:
            source = await run_in_threadpool(upload_source, path, shown)
        except SemanticMapsError:
            path.unlink(missing_ok=True)
            raise
        return _manager(request).create(source, particles, seed, play=play).info()

    @app.get("/api/sessions", dependencies=[Read], tags=["sessions"])
    async def list_sessions(request: Request) -> list[SessionInfo]:
        return [s.info() for s in _manager(request).list()]

    @app.get("/api/sessions/{session_id}", dependencies=[Read], tags=["sessions"])
    async def get_session(request: Request, session_id: str) -> SessionInfo:
        return session(request, session_id).info()

    @app.delete(
        "/api/sessions/{session_id}", status_code=204, dependencies=[Guide], tags=["sessions"]
    )
    async def delete_session(request: Request, session_id: str) -> Response:
        await run_in_threadpool(_manager(request).delete, session_id)
        return Response(status_code=204)

    async def control(request: Request, session_id: str, command: Control) -> SessionInfo:
        future = await run_in_threadpool(session(request, session_id).control, command)
        return await _wait(future, settings)

    @app.post("/api/sessions/{session_id}/replay/play", dependencies=[Guide], tags=["replay"])
    async def play(request: Request, session_id: str) -> SessionInfo:
        return await control(request, session_id, PlayControl())

    @app.post("/api/sessions/{session_id}/replay/pause", dependencies=[Guide], tags=["replay"])
    async def pause(request: Request, session_id: str) -> SessionInfo:
        return await control(request, session_id, PauseControl())

    @app.post("/api/sessions/{session_id}/replay/step", dependencies=[Guide], tags=["replay"])
    async def step(
        request: Request, session_id: str, nodes: Annotated[int, Query(ge=1, le=100_000)] = 1
    ) -> SessionInfo:
        """Pause, then map until ``nodes`` more nodes are in the map."""
        return await control(request, session_id, StepControl(nodes=nodes))

    @app.post("/api/sessions/{session_id}/replay/seek", dependencies=[Guide], tags=["replay"])
    async def seek(
        request: Request, session_id: str, node: int | None = None, t: float | None = None
    ) -> SessionInfo:
        """Go to node index ``node`` or tour time ``t`` (re-runs from the start if behind)."""
        return await control(request, session_id, control_from(SeekControl, node=node, t=t))

    @app.post("/api/sessions/{session_id}/replay/speed", dependencies=[Guide], tags=["replay"])
    async def speed(request: Request, session_id: str, factor: str) -> SessionInfo:
        """Message time x ``factor``; 0 or ``max``: as fast as possible."""
        return await control(request, session_id, control_from(SpeedControl, factor=factor))

    @app.get("/api/sessions/{session_id}/snapshot", dependencies=[Read], tags=["maps"])
    async def snapshot(request: Request, session_id: str, mode: Mode = "semantic") -> dict:
        """The latest published snapshot of the particle set (``core.mapping.snapshot``)."""
        return _published(session(request, session_id), mode).to_dict()

    @app.get("/api/sessions/{session_id}/route", dependencies=[Read], tags=["maps"])
    async def route(request: Request, session_id: str, to: str) -> dict:
        """From the robot to ``to``: the top particle's shortest path to that label's node."""
        return exports.route(_published(session(request, session_id), "semantic"), to)

    _export_routes(app, settings, session)


def _export_routes(app: FastAPI, settings: Settings, session) -> None:
    async def on_worker(request: Request, session_id: str, mode: Mode, fn) -> Any:
        current = session(request, session_id)
        future = await run_in_threadpool(current.query, lambda d: fn(_engine(d, mode), d))
        return await _wait(future, settings)

    @app.get("/api/sessions/{session_id}/export/result.json", dependencies=[Read], tags=["exports"])
    async def result(request: Request, session_id: str, mode: Mode = "semantic") -> dict:
        """The ``replay --out`` JSON: tour, mode, config, snapshot, timing, metrics."""
        return await on_worker(
            request,
            session_id,
            mode,
            lambda e, d: exports.result_dict(d.source.name, e, d.source.header, d.source.path),
        )

    @app.get("/api/sessions/{session_id}/export/map.pgm", dependencies=[Read], tags=["exports"])
    async def map_pgm(
        request: Request,
        session_id: str,
        mode: Mode = "semantic",
        resolution_m: Annotated[float, Query(ge=0.02, le=1.0)] = 0.1,
    ) -> Response:
        grid = await on_worker(
            request, session_id, mode, lambda e, d: exports.top_grid(e, resolution_m)
        )
        return Response(exports.pgm_bytes(grid), media_type="image/x-portable-graymap")

    @app.get("/api/sessions/{session_id}/export/map.yaml", dependencies=[Read], tags=["exports"])
    async def map_yaml(
        request: Request,
        session_id: str,
        mode: Mode = "semantic",
        resolution_m: Annotated[float, Query(ge=0.02, le=1.0)] = 0.1,
    ) -> PlainTextResponse:
        grid = await on_worker(
            request, session_id, mode, lambda e, d: exports.top_grid(e, resolution_m)
        )
        return PlainTextResponse(exports.map_yaml(grid), media_type="application/yaml")

    @app.get("/api/sessions/{session_id}/export/graph.g2o", dependencies=[Read], tags=["exports"])
    async def graph(
        request: Request, session_id: str, mode: Mode = "semantic"
    ) -> PlainTextResponse:
        return PlainTextResponse(
            await on_worker(request, session_id, mode, lambda e, d: exports.g2o_text(e))
        )

    @app.get(
        "/api/sessions/{session_id}/export/regions.json", dependencies=[Read], tags=["exports"]
    )
    async def regions(request: Request, session_id: str, mode: Mode = "semantic") -> dict:
        return exports.regions(_published(session(request, session_id), mode))


def _engine(driver, mode: Mode):
    engine = driver.engine if mode == "semantic" else driver.baseline
    if engine is None:
        raise SessionConflict(f"this session has no {mode} engine")
    return engine


def _published(session: Session, mode: Mode):
    published = session.published
    snapshot = published.snapshot if mode == "semantic" else published.baseline
    if snapshot is None:
        raise SessionConflict("this session runs no baseline")
    return snapshot


def main_serve(
    tour: str | None = None,
    host: str | None = None,
    port: int | None = None,
    viser_port: int | None = None,
) -> int:
    """``semantic-maps serve``: the API and the viser viewer, replaying a tour at once."""
    import uvicorn

    from core.tours.samples import DEFAULT_TOUR

    given = {"host": host, "port": port, "viser_port": viser_port}
    settings = Settings(**{k: v for k, v in given.items() if v is not None})
    name = tour or DEFAULT_TOUR
    try:
        source = local_source(name, settings.tours_dir())
    except SemanticMapsError as error:
        print(f"semantic-maps: error: {error}")
        return 2

    def start(manager: SessionManager) -> None:
        session = manager.create(source, play=True)
        print(f"session {session.id}: replaying {source.name}")
        _start_viewer(manager, session, settings)

    print(f"API: http://{settings.host}:{settings.port}/docs")
    uvicorn.run(
        create_app(settings, on_start=start),
        host=settings.host,
        port=settings.port,
        ws_max_size=max(16 * 2**20, 2 * settings.max_message_bytes),
    )
    return 0


def _start_viewer(manager: SessionManager, session: Session, settings: Settings) -> None:
    """The viser viewer as a scene sink, its controls aimed at the chosen session."""
    try:
        from frontend import ViewerCallbacks, start_viewer
    except ImportError as error:
        print(f"viser viewer skipped: the frontend is not available ({error})")
        return
    callbacks = _viewer_callbacks(manager, session.id, ViewerCallbacks)
    manager.add_sink(start_viewer(settings.viser_port, callbacks, host=settings.host))
    print(f"viser: http://{settings.host}:{settings.viser_port}")


def _viewer_callbacks(manager: SessionManager, session_id: str, callbacks: type) -> Any:
    """Viewer GUI actions as session commands (viser threads only enqueue)."""
    current = {"id": session_id}

    def send(command: Control | UtteranceMessage) -> None:
        try:
            session = manager.get(current["id"])
            if isinstance(command, UtteranceMessage):
                session.accept_input(command.model_copy(update={"t": session.last_input_t or 0}))
            else:
                session.control(command)
        except SemanticMapsError as error:
            log.warning("viewer command refused: %s", error)

    def seek(fraction: float) -> None:
        span = manager.get(current["id"]).info().t_span
        if span is not None:
            send(SeekControl(t=span[0] + fraction * (span[1] - span[0])))

    return callbacks(
        on_utterance=lambda text: send(UtteranceMessage(t=0, text=text)),
        on_play=lambda: send(PlayControl()),
        on_pause=lambda: send(PauseControl()),
        on_step=lambda: send(StepControl()),
        on_seek=seek,
        on_speed=lambda factor: send(SpeedControl(factor=max(factor, 0))),
        on_select_session=lambda chosen: current.update(id=chosen),
    )

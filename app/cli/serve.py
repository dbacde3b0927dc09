"""The web application and its robot-side client: ``serve``, ``stream``.

``serve`` is the one place that joins the server and the viser viewer: the server never
imports ``frontend``; here the viewer becomes a scene sink of the session manager and its
GUI actions become session commands.
"""

from __future__ import annotations

import argparse
import logging
from typing import TYPE_CHECKING, Any

from core.errors import SemanticMapsError

if TYPE_CHECKING:
    from app.session.manager import SessionManager
    from app.session.protocol import Control
    from app.session.session import Session
    from app.settings import Settings
    from core.tours.format import UtteranceMessage

log = logging.getLogger(__name__)


def main_serve(
    tour: str | None = None,
    host: str | None = None,
    port: int | None = None,
    viser_port: int | None = None,
) -> int:
    """``semantic-maps serve``: the API and the viser viewer, replaying a tour at once."""
    import uvicorn

    from app.server.factory import create_app
    from app.session.tour_sources import local_source
    from app.settings import Settings
    from core.tours.samples import DEFAULT_TOUR

    given = {"host": host, "port": port, "viser_port": viser_port}
    settings = Settings(**{k: v for k, v in given.items() if v is not None})
    try:
        source = local_source(tour or DEFAULT_TOUR, settings.tours_dir())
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
    from app.session.protocol import (
        PauseControl,
        PlayControl,
        SeekControl,
        SpeedControl,
        StepControl,
    )
    from core.tours.format import UtteranceMessage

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


def _serve(args: argparse.Namespace) -> int:
    return main_serve(args.tour, args.host, args.port, args.viser_port)


def _stream(args: argparse.Namespace) -> int:
    from app.clients.streamer import main_stream

    code, text = main_stream(args.tour, args.url, args.speed, args.token)
    print(text)
    return code


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register this group's subcommands."""
    serve = commands.add_parser(
        "serve", help="the web application: API, websockets and the viser scene, replaying a tour"
    )
    serve.add_argument("--tour", help="sample tour name or path (default: stata_floor1)")
    serve.add_argument("--host")
    serve.add_argument("--port", type=int)
    serve.add_argument("--viser-port", type=int)
    serve.set_defaults(run=_serve)

    stream = commands.add_parser(
        "stream", help="play a tour file into a live session, as a robot would"
    )
    stream.add_argument("tour", help="path or sample tour name")
    stream.add_argument(
        "--url",
        required=True,
        help="ws://HOST:PORT/ws/sessions/ID/input, "
        "or the server's http:// base URL to create a live session",
    )
    stream.add_argument("--speed", type=float, default=1.0, help="real-time factor")
    stream.add_argument("--token", help="guide token, when the server requires one")
    stream.set_defaults(run=_stream)

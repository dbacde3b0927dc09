"""The web application and its robot-side client: ``serve``, ``stream``.

``serve`` is the one place that joins the server and the viser viewer: the server never
imports ``frontend``; here the viewer becomes a scene sink of the session manager, its
browsers' actions become session commands, and it gets the API's tokens. A server bound
to a non-loopback address without tokens is an open door: ``serve`` refuses it unless
``--insecure-demo`` says so, or ``--token-file`` provides (or generates) the tokens.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

from app.cli.serve_guards import exposure_refusal as exposure_refusal
from app.cli.serve_guards import is_loopback as is_loopback
from app.cli.serve_guards import tls_refusal as tls_refusal
from app.cli.serve_guards import tokens_from_file as tokens_from_file
from core.errors import SemanticMapsError

if TYPE_CHECKING:
    from app.session.manager import SessionManager
    from app.session.protocol import Control
    from app.settings import Settings

log = logging.getLogger(__name__)


def main_serve(
    tour: str | None = None,
    host: str | None = None,
    port: int | None = None,
    viser_port: int | None = None,
    insecure_demo: bool = False,
    token_file: Path | None = None,
    ssl_certfile: Path | None = None,
    ssl_keyfile: Path | None = None,
    allowed_origins: list[str] | None = None,
    mode: str = "semantic",
) -> int:
    """``semantic-maps serve``: the API and the viser viewer, replaying a tour at once.

    With ``ssl_certfile`` and ``ssl_keyfile`` the API (and the guide's microphone page) is
    served over HTTPS: a browser gives a page a microphone only on localhost or HTTPS."""
    import uvicorn

    from app.server.factory import create_app
    from app.session.tour_sources import local_source
    from app.settings import Settings
    from core.tours.samples import DEFAULT_TOUR

    given: dict[str, Any] = {"host": host, "port": port, "viser_port": viser_port}
    given["allowed_origins"] = allowed_origins or None
    settings = Settings(**{k: v for k, v in given.items() if v is not None})
    try:
        if token_file is not None and not settings.auth_enabled:
            settings = settings.model_copy(update=tokens_from_file(token_file))
        refusal = exposure_refusal(settings, insecure_demo) or tls_refusal(
            ssl_certfile, ssl_keyfile
        )
        if refusal:
            raise SemanticMapsError(refusal)
        source = local_source(tour or DEFAULT_TOUR, settings.tours_dir())
    except (SemanticMapsError, OSError, ValueError) as error:
        print(f"semantic-maps: error: {error}")
        return 2
    if insecure_demo and not settings.auth_enabled:
        print(f"WARNING: no tokens on {settings.host}: anyone who reaches it may speak and control")

    def start(manager: SessionManager) -> None:
        session = manager.create(source, play=True, mode=mode)
        print(f"session {session.id}: replaying {source.name} ({mode} run, baseline beside)")
        _start_viewer(manager, settings, "https" if ssl_certfile else "http")

    scheme = "https" if ssl_certfile else "http"
    print(f"API: {scheme}://{settings.host}:{settings.port}/docs")
    print(f"viewer: {scheme}://{settings.host}:{settings.port}/viewer")
    print(f"guide microphone: {scheme}://{settings.host}:{settings.port}/guide?session=ID")
    uvicorn.run(
        create_app(settings, on_start=start),
        host=settings.host,
        port=settings.port,
        ws_max_size=max(16 * 2**20, 2 * settings.max_message_bytes),
        ssl_certfile=None if ssl_certfile is None else str(ssl_certfile),
        ssl_keyfile=None if ssl_keyfile is None else str(ssl_keyfile),
    )
    return 0


def _start_viewer(manager: SessionManager, settings: Settings, api_scheme: str = "http") -> None:
    """The viser viewer as a scene sink, behind the API's tokens."""
    try:
        from frontend import Access, ViewerCallbacks, start_viewer
    except ImportError as error:
        print(f"viser viewer skipped: the frontend is not available ({error})")
        return
    access = Access(role_of=settings.role_of, auth_enabled=settings.auth_enabled)
    import dataclasses

    callbacks = dataclasses.replace(
        viewer_callbacks(manager, ViewerCallbacks), api_port=settings.port, api_scheme=api_scheme
    )
    sink = start_viewer(
        settings.viser_port,
        callbacks,
        settings.host,
        access=access,
    )
    manager.add_sink(sink)
    print(f"viser: http://{settings.host}:{settings.viser_port}")


def viewer_callbacks(manager: SessionManager, callbacks: type) -> Any:
    """Browser actions as session commands (viser threads only enqueue); refusals raise
    ``SemanticMapsError`` back to the browser that asked."""
    from app.session.protocol import (
        PauseControl,
        PlayControl,
        SeekControl,
        SpeedControl,
        StepControl,
        UtteranceInput,
    )
    from frontend.callbacks import MAX_UTTERANCE_CHARS, clamp_fraction, clamp_speed

    def control(session_id: str, command: Control) -> None:
        manager.get(session_id).control(command)

    def say(session_id: str, text: str) -> None:
        if len(text) > MAX_UTTERANCE_CHARS:
            raise SemanticMapsError(f"too long: at most {MAX_UTTERANCE_CHARS} characters")
        session = manager.get(session_id)
        state = session.info().state
        if state in ("finished", "failed", "closed"):
            raise SemanticMapsError(
                f"the tour has {state}: words are no longer placed on the map "
                "(seek back to speak again)"
            )
        # stamped by the worker when it is applied: right during a stream and after a seek
        session.accept_input(UtteranceInput(text=text))

    def seek(session_id: str, fraction: float) -> None:
        span = manager.get(session_id).info().t_span
        if span is None:
            raise SemanticMapsError("a live session cannot seek")
        fraction = clamp_fraction(fraction)
        control(session_id, SeekControl(t=span[0] + fraction * (span[1] - span[0])))

    def info(session_id: str) -> Any:
        try:
            return manager.get(session_id).info()
        except SemanticMapsError:
            return None

    def export(session_id: str, kind: str, mode: str) -> Any:
        from app.server.routers.viewer import export_files

        timeout_s = manager.settings.command_timeout_s
        return export_files(manager.get(session_id), kind, mode, timeout_s)

    def undo(session_id: str) -> None:
        manager.get(session_id).undo_last_utterance().result(manager.settings.command_timeout_s)

    return callbacks(
        on_utterance=say,
        on_play=lambda sid: control(sid, PlayControl()),
        on_pause=lambda sid: control(sid, PauseControl()),
        on_step=lambda sid: control(sid, StepControl()),
        on_seek=seek,
        on_speed=lambda sid, factor: control(sid, SpeedControl(factor=clamp_speed(factor))),
        live_sessions=lambda: [session.id for session in manager.list()],
        session_info=info,
        events_of=lambda sid: manager.get(sid).hub,
        on_export=export,
        on_undo=undo,
    )


def _serve(args: argparse.Namespace) -> int:
    return main_serve(
        args.tour,
        args.host,
        args.port,
        args.viser_port,
        args.insecure_demo,
        args.token_file,
        args.ssl_certfile,
        args.ssl_keyfile,
        args.allowed_origin,
        args.mode,
    )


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
    serve.add_argument("--host", help="address to bind (default 127.0.0.1: this machine only)")
    serve.add_argument("--port", type=int)
    serve.add_argument("--viser-port", type=int)
    serve.add_argument(
        "--token-file",
        type=Path,
        help="JSON file with the guide and reviewer tokens, generated (and printed once) "
        "when missing; ignored when SEMANTIC_MAPS_*_TOKEN are set",
    )
    serve.add_argument(
        "--insecure-demo",
        action="store_true",
        help="allow a non-loopback --host without tokens (anyone may speak and control)",
    )
    serve.add_argument(
        "--ssl-certfile",
        type=Path,
        help="PEM certificate: serve the API over HTTPS (a remote guide's microphone page "
        "needs it; localhost does not)",
    )
    serve.add_argument("--ssl-keyfile", type=Path, help="the certificate's PEM private key")
    serve.add_argument(
        "--mode",
        choices=("semantic", "labels", "baseline"),  # core.config.MODES, imported late
        default="semantic",
        help="the run of the replayed session (labels: language only labels the map, "
        "allocentric descriptions included; baseline: egocentric labels only)",
    )
    serve.add_argument(
        "--allowed-origin",
        action="append",
        metavar="ORIGIN",
        help="a browser origin (scheme://host[:port]) besides the server's own that may "
        "call the API and its websockets; repeatable (default: none)",
    )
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

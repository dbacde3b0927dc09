"""The web application and its robot-side client: ``serve``, ``stream``."""

from __future__ import annotations

import argparse


def _serve(args: argparse.Namespace) -> int:
    from app.server.factory import main_serve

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

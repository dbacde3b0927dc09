"""The ``semantic-maps`` command line: one module per command group, assembled here.

Every project error becomes one line on stderr and exit status 2; nothing heavy is
imported until a subcommand needs it. All text the commands print is formatted in
``app.cli``; ``core`` returns data.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from app.cli import bench, bridge, language, replay, serve, tours, transcribe
from core.errors import SemanticMapsError

GROUPS = (tours, replay, language, bench, serve, bridge, transcribe)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="semantic-maps", description="Learn semantic maps from narrated robot tours."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    for group in GROUPS:
        group.add_commands(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except SemanticMapsError as error:
        print(f"semantic-maps: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("semantic-maps: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

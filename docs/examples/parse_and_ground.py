"""Parse a description, then watch one map ground it.

    python docs/examples/parse_and_ground.py "The gym is down the hallway"

The words are parsed into spatial description clauses (figure, relation, landmark). The
tour (default: stata_floor1) is then mapped, and the words are said just after the guide
first names the description's landmark ("We are in the hallway"), or at ``--at`` seconds.
It prints what became of the words (queued, then grounded at some node, or not understood)
and the top particle's likeliest nodes for the figure's label.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator

from core.config import EngineConfig
from core.language.parser import ParseResult, parse
from core.mapping.engine import Engine
from core.tours.format import Message, UtteranceMessage
from core.tours.io import TourReader
from core.tours.samples import resolve_tour


def said_after_landmark(path: str, landmark: str | None) -> float | None:
    """The time the guide first names ``landmark`` as the place they are in, plus 2 s."""
    with TourReader(path) as reader:
        for message in reader:
            if isinstance(message, UtteranceMessage) and landmark is not None:
                heard = parse(message.text)
                if any(c.kind == "egocentric" and c.figure == landmark for c in heard.clauses):
                    return message.t + 2.0
    return None


def with_words(messages: Iterator[Message], text: str, at_s: float) -> Iterator[Message]:
    """The tour's messages with ``text`` said at ``at_s`` (in time order)."""
    pending = True
    for message in messages:
        if pending and message.t >= at_s:
            pending = False
            yield UtteranceMessage(t=at_s, text=text)
        yield message


def ground(path: str, text: str, at_s: float, particles: int) -> Engine:
    with TourReader(path) as reader:
        engine = Engine(reader.header, EngineConfig(particles=particles, seed=0))
        for message in with_words(iter(reader), text, at_s):
            engine.feed(message)
        engine.finish()
    return engine


def report(engine: Engine, text: str, parsed: ParseResult) -> None:
    for event in engine.language:
        if event.text == text:
            print(f"node {event.node}: {event.status} {event.detail}".rstrip())
    figures = {c.figure for c in parsed.clauses}
    top = engine.snapshot().top
    for figure in sorted(figures):
        nodes = sorted(top.nodes, key=lambda n: -n.labels.get(figure, 0.0))[:3]
        for node in nodes:
            x, y, _ = node.pose
            print(
                f"{figure}: node {node.id} at ({x:.1f}, {y:.1f}) m, p = {node.labels[figure]:.2f}"
            )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("text", nargs="?", default="The gym is down the hallway")
    parser.add_argument("--tour", default="stata_floor1")
    parser.add_argument("--at", type=float, help="when the words are said, tour seconds")
    parser.add_argument("--particles", type=int, default=5)
    args = parser.parse_args()
    parsed = parse(args.text)
    print(f"{args.text!r}: {parsed.to_json()}")
    if not parsed.understood:
        return 1
    path = str(resolve_tour(args.tour))
    landmark = next((c.landmark for c in parsed.clauses if c.landmark), None)
    at_s = args.at if args.at is not None else said_after_landmark(path, landmark)
    if at_s is None:
        print(f"the tour never names {landmark!r}; give --at SECONDS")
        return 1
    print(f"said at t = {at_s:.1f} s")
    report(ground(path, args.text, at_s, args.particles), args.text, parsed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

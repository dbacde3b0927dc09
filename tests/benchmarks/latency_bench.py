"""Latency benchmark of the served viewer: ``python -m tests.benchmarks.latency_bench``.

Starts the real server (``semantic-maps serve`` in a subprocess, on free ports), replays a
tour at ``--speed`` times real time, and, as a guide would, types utterances on the input
socket while listening on the events socket: the latency of an utterance is the time from
sending it to the first ``utterance`` event with its text (``received``, emitted by the
session worker when it feeds the words to the engine). Meanwhile a headless Chromium
(Playwright, when installed, with ``/usr/bin/chromium``) shows the viser page and counts
the websocket frames it receives: the scene update rate a browser sees.

Numbers only: timing claims come from here, never from a timed unit test (DESIGN.md, 12).
The server subprocess is ``tests.benchmarks.served_tour`` (the browser test's too).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
import time
from collections.abc import Sequence

import numpy as np

from tests.benchmarks.served_tour import CHROMIUM, CHROMIUM_ARGS, ServedTour, serve_tour

PLACES = (
    "kitchen",
    "library",
    "copy room",
    "conference room",
    "cafeteria",
    "lounge",
    "mail room",
    "office",
    "server room",
    "auditorium",
    "classroom",
    "workshop",
    "storage room",
    "reception",
    "bathroom",
    "stairwell",
    "atrium",
    "printer room",
    "reading room",
    "study room",
    "break room",
    "lecture hall",
    "coat room",
    "music room",
    "seminar room",
)
TEMPLATES = (
    "This is the {}",
    "The {} is down the hallway",
    "We are in the {}",
    "The {} is across the lobby",
)  # egocentric and allocentric, alternating


def utterance_texts(count: int) -> list[str]:
    """Distinct guide texts, egocentric and allocentric in turn (unique up to 100)."""
    return [
        TEMPLATES[i % len(TEMPLATES)].format(PLACES[(i // len(TEMPLATES)) % len(PLACES)])
        for i in range(count)
    ]


async def measure_utterances(
    served: ServedTour, texts: Sequence[str], spacing_s: float, timeout_s: float = 60.0
) -> tuple[list[float], dict]:
    """Send ``texts`` on the input socket; ms from each send to its first utterance event.

    Also returns counts of the other events seen meanwhile (node_added, outcomes).
    """
    import websockets

    sent: dict[str, list[float]] = {}
    latencies_ms: list[float] = []
    seen = {"node_added": 0, "outcomes": 0}
    async with (
        websockets.connect(served.socket_url("events"), max_size=None) as events,
        websockets.connect(served.socket_url("input"), max_size=None) as guide,
    ):
        await events.recv()  # the session_state greeting: subscribed from here on

        async def listen() -> None:
            async for raw in events:
                event = json.loads(raw)
                if event["type"] == "node_added":
                    seen["node_added"] += 1
                elif event["type"] == "utterance" and event["status"] == "received":
                    pending = sent.get(event["text"])
                    if pending:
                        latencies_ms.append((time.perf_counter() - pending.pop(0)) * 1e3)
                elif event["type"] == "utterance" and event["text"] in texts:
                    seen["outcomes"] += 1

        listener = asyncio.create_task(listen())
        for text in texts:
            sent.setdefault(text, []).append(time.perf_counter())
            await guide.send(json.dumps({"type": "utterance", "text": text}))
            await asyncio.sleep(spacing_s)
        deadline = time.monotonic() + timeout_s
        while len(latencies_ms) < len(texts) and time.monotonic() < deadline:
            await asyncio.sleep(0.05)
        listener.cancel()
    return latencies_ms, seen


async def count_scene_frames(viser_url: str, window_s: float, ready: asyncio.Event) -> dict:
    """Open the viser page headless; websocket frames it receives over ``window_s``."""
    from playwright.async_api import async_playwright

    frames: list[tuple[float, int]] = []
    async with async_playwright() as p:
        browser = await p.chromium.launch(
            executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS), headless=True
        )
        page = await browser.new_page(viewport={"width": 1280, "height": 800})
        page.on(
            "websocket",
            lambda ws: ws.on(
                "framereceived", lambda payload: frames.append((time.perf_counter(), len(payload)))
            ),
        )
        await page.goto(viser_url)
        await page.wait_for_selector("canvas", timeout=30_000)
        await asyncio.sleep(1.0)  # the initial scene arrives in a burst; measure after it
        ready.set()
        start = time.perf_counter()
        await asyncio.sleep(window_s)
        await browser.close()
    inside = [size for t, size in frames if t >= start]
    return {"frames_per_s": len(inside) / window_s, "kb_per_s": sum(inside) / 1e3 / window_s}


def summary_ms(values: Sequence[float]) -> str:
    if not values:
        return "no utterance came back"
    p50, p95 = np.percentile(values, [50, 95])
    return f"p50 {p50:.1f} ms, p95 {p95:.1f} ms, max {max(values):.1f} ms (n={len(values)})"


async def _run(served: ServedTour, args: argparse.Namespace) -> None:
    served.control("speed", factor=args.speed)
    rate, ready = None, asyncio.Event()
    if CHROMIUM.exists() and not args.no_browser:
        try:
            import playwright  # noqa: F401 - the dev extra

            rate = asyncio.create_task(count_scene_frames(served.viser, args.window, ready))
        except ImportError:
            print(
                "scene update rate: skipped (playwright is not installed: pip install -e '.[dev]')"
            )
    if rate is not None:
        await asyncio.wait_for(ready.wait(), 60)
    before = served.info()
    texts = utterance_texts(args.utterances)
    latencies, seen = await measure_utterances(served, texts, args.spacing)
    after = served.info()
    print(
        f"{before['tour']}, {before['particles']} particles, {args.speed:g}x: tour time "
        f"{before['t'] or 0:.1f} -> {after['t'] or 0:.1f} s, nodes {before['nodes']} -> "
        f"{after['nodes']} ({seen['node_added']} node_added events), state {after['state']}"
    )
    print(
        f"utterance send -> first event ({len(texts)} sent, {args.spacing:g} s apart): "
        f"{summary_ms(latencies)}; later events for them (labelled, queued, grounded, ...): "
        f"{seen['outcomes']}"
    )
    if rate is not None:
        measured = await rate
        print(
            f"scene updates seen by the browser over {args.window:g} s: "
            f"{measured['frames_per_s']:.1f} websocket frames/s, "
            f"{measured['kb_per_s']:.1f} kB/s"
        )
    else:
        print("scene update rate: skipped (no browser)")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tests.benchmarks.latency_bench",
        description=("utterance latency and scene update rate of the served viewer"),
    )
    parser.add_argument("--utterances", type=int, default=100)
    parser.add_argument("--speed", type=float, default=10.0, help="replay x real time")
    parser.add_argument("--spacing", type=float, default=0.2, help="s between utterances")
    parser.add_argument("--tour", default="stata_floor1")
    parser.add_argument("--particles", type=int, help="default: the server's setting")
    parser.add_argument("--window", type=float, default=10.0, help="s of scene updates")
    parser.add_argument("--no-browser", action="store_true", help="skip the update rate")
    args = parser.parse_args(argv)
    with serve_tour(args.tour, args.particles) as served:
        print(f"serving {args.tour}: API {served.api}, viser {served.viser}, log {served.log_path}")
        asyncio.run(_run(served, args))
    return 0


if __name__ == "__main__":
    sys.exit(main())

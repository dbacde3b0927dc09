"""Latency benchmark of the served viewer as a guide sees it:
``python -m tests.benchmarks.latency_bench``.

For each ``--speeds`` value it starts the real server (``semantic-maps serve`` in a
subprocess, on free ports, ``--particles`` particles), opens the viser page in headless
Chromium (Playwright, ``/usr/bin/chromium``) and, as a guide would, types utterances into
the Guide tab's Say box and presses Enter. It measures in the browser:

- **ack**: Enter → the history row quoting the words (its "received" row);
- **outcome**: Enter → the same row showing what became of the words (labelled, waiting to
  ground, grounded, not understood): parsed when the words' node is finished;
- **frames/s**: websocket frames the page received while the tour played (scene updates).

Numbers only: timing claims come from here, never from a timed unit test (DESIGN.md, 12).
"""

from __future__ import annotations

import argparse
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
OUTCOMES = ("labelled", "waiting to ground", "grounded", "not understood")
# The history row of ``text`` showing ``status`` (one of the words the panel shows).
ROW_JS = """([text, statuses]) => {
  const body = document.body.innerText;
  return statuses.some((s) => body.includes(`\u201c${text}\u201d ${s}`));
}"""


def utterance_texts(count: int) -> list[str]:
    """Distinct guide texts, egocentric and allocentric in turn (unique up to 100)."""
    return [
        TEMPLATES[i % len(TEMPLATES)].format(PLACES[(i // len(TEMPLATES)) % len(PLACES)])
        for i in range(count)
    ]


def _open_guide(browser, url: str):
    page = browser.new_context(viewport={"width": 1280, "height": 800}).new_page()
    frames: list[float] = []
    page.on("websocket", lambda ws: ws.on("framereceived", lambda _p: frames.append(time.time())))
    page.goto(url)
    page.wait_for_selector("canvas", timeout=60_000)
    page.get_by_role("tab", name="Guide", exact=True).click(timeout=60_000)
    return page, frames


def _say_box(page):
    row = page.locator("div.mantine-Flex-root").filter(has=page.locator("label", has_text="Say"))
    return row.last.locator("input:not([type=hidden])").first


def measure(
    served: ServedTour, texts: Sequence[str], spacing_s: float, timeout_s: float, paused: bool
):
    """Type each text, Enter; ms to its received row and (playing) to its outcome row;
    frames/s."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
    from playwright.sync_api import sync_playwright

    acks, outcomes, missed = [], [], 0
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS), headless=True
        )
        page, frames = _open_guide(browser, served.viser)
        page.wait_for_timeout(2000)  # the first scene arrives in a burst
        box, start = _say_box(page), time.time()
        for text in texts:
            box.fill(text)
            sent = time.perf_counter()
            box.press("Enter")
            try:
                page.wait_for_function(
                    ROW_JS,
                    arg=[text, ["received", *OUTCOMES]],
                    polling="raf",
                    timeout=timeout_s * 1000,
                )
                acks.append((time.perf_counter() - sent) * 1e3)
                if paused:  # no node is finished: no outcome comes
                    continue
                page.wait_for_function(
                    ROW_JS, arg=[text, list(OUTCOMES)], polling="raf", timeout=timeout_s * 1000
                )
                outcomes.append((time.perf_counter() - sent) * 1e3)
            except PlaywrightTimeout:
                missed += 1
            page.wait_for_timeout(spacing_s * 1000)
        elapsed = time.time() - start
        rate = sum(1 for t in frames if t >= start) / elapsed
        browser.close()
    return acks, outcomes, missed, rate


def summary_ms(values: Sequence[float]) -> str:
    if not values:
        return "none came"
    p50, p95 = np.percentile(values, [50, 95])
    return f"p50 {p50:.0f} ms, p95 {p95:.0f} ms, max {max(values):.0f} ms (n={len(values)})"


def run_speed(args: argparse.Namespace, speed: float) -> None:
    with serve_tour(args.tour, args.particles) as served:
        served.control("speed", factor=speed)
        if args.paused:  # the engine idle: what the viewer's own path costs
            time.sleep(10)
            served.control("pause")
        before = served.info()
        texts = utterance_texts(args.utterances)
        acks, outcomes, missed, rate = measure(
            served, texts, args.spacing, args.timeout, args.paused
        )
        after = served.info()
    print(
        f"{before['tour']}, {before['particles']} particles, {speed:g}x: nodes "
        f"{before['nodes']} -> {after['nodes']}, state {after['state']}"
    )
    print(f"  Enter -> received row: {summary_ms(acks)}")
    print(
        f"  Enter -> outcome row:  {summary_ms(outcomes)}; no row in {args.timeout:g} s: {missed}"
    )
    print(f"  websocket frames the page received: {rate:.1f} frames/s")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tests.benchmarks.latency_bench",
        description="browser-observed utterance latency and scene update rate of the viewer",
    )
    parser.add_argument("--utterances", type=int, default=20, help="per speed")
    parser.add_argument("--speeds", type=float, nargs="+", default=[1.0, 4.0])
    parser.add_argument("--spacing", type=float, default=1.0, help="s between utterances")
    parser.add_argument("--tour", default="stata_floor1")
    parser.add_argument("--particles", type=int, default=10)
    parser.add_argument("--timeout", type=float, default=15.0, help="s to wait for a row")
    parser.add_argument(
        "--paused", action="store_true", help="pause the replay first: the ack path alone"
    )
    args = parser.parse_args(argv)
    if not CHROMIUM.exists():
        print(f"{CHROMIUM} is missing: the latency bench needs a browser")
        return 2
    for speed in args.speeds:
        run_speed(args, speed)
    return 0


if __name__ == "__main__":
    sys.exit(main())

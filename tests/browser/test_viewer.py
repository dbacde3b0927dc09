"""The served viewer in a real browser: the scene fills in as a replay maps, and words typed
into the guide panel reach the engine.

Runs ``semantic-maps serve`` (a subprocess on free ports, 3 particles) and drives headless
Chromium through Playwright. Needs ``/usr/bin/chromium`` (CI installs it; ``.ci/run``).
"""

from __future__ import annotations

import json
import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from tests.benchmarks.served_tour import CHROMIUM, CHROMIUM_ARGS, ServedTour, serve_tour

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason=(f"{CHROMIUM} is missing: the browser test needs Chromium (apt-get install chromium)"),
)
playwright = pytest.importorskip(
    "playwright.sync_api", reason=("playwright is missing: pip install -e '.[dev]'")
)
cv2 = pytest.importorskip("cv2")

TEXT = "This is the gym"
VIEWPORT = {"width": 1280, "height": 800}
MAP_SHARE = 0.65  # the GUI panel floats over the right of the canvas; compare left of it


def wait_for(predicate, timeout_s: float, what: str, served: ServedTour, step_s: float = 0.2):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(step_s)
    raise AssertionError(
        f"timed out after {timeout_s:.0f} s waiting for {what}; server log:\n{served.log_tail()}"
    )


def decoded(png: bytes) -> np.ndarray:
    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert image is not None and image.shape[:2] == (VIEWPORT["height"], VIEWPORT["width"])
    return image


def map_area(image: np.ndarray) -> np.ndarray:
    return image[:, : int(image.shape[1] * MAP_SHARE)].astype(np.int16)


def shot(page, tmp_path: Path, name: str) -> np.ndarray:
    path = tmp_path / f"browser_{name}.png"
    png = page.screenshot(path=str(path))
    shutil.copy(path, f"/tmp/browser_{name}.png")
    return decoded(png)


def dismiss_notifications(page) -> None:
    """viser warns about software WebGL in a toast over the map: close it."""
    close = page.locator("button.mantine-Notification-closeButton")
    for i in reversed(range(close.count())):
        close.nth(i).click()


def say_box(page):
    """The guide panel's "Say" text input (viser's label is not tied to the input's id)."""
    row = page.locator("div.mantine-Flex-root").filter(
        has=page.locator("label", has_text=re.compile(r"^\s*Say\s*$"))
    )
    return row.locator("input.mantine-TextInput-input").first


def first_utterance(events_url: str, text: str, timeout_s: float) -> dict | None:
    """The first ``received`` utterance event with ``text`` on the events socket."""
    from websockets.sync.client import connect

    deadline = time.monotonic() + timeout_s
    with connect(events_url, max_size=None) as events:
        while (left := deadline - time.monotonic()) > 0:
            try:
                event = json.loads(events.recv(timeout=left))
            except TimeoutError:
                return None
            if (event["type"], event.get("text"), event.get("status")) == (
                "utterance",
                text,
                "received",
            ):
                return event
    return None


def drawn(image: np.ndarray) -> np.ndarray:
    """Pixels of the map area that differ from its background (the median colour)."""
    area = map_area(image)
    background = np.median(area.reshape(-1, 3), axis=0)
    return np.abs(area - background).max(axis=2) > 40


def changed(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of the map area whose colour changed noticeably from ``a`` to ``b``."""
    return float((np.abs(map_area(a) - map_area(b)).max(axis=2) > 40).mean())


def settle(page, tmp_path: Path, name: str, done, timeout_s: float = 20.0) -> np.ndarray:
    """Screenshots until ``done(image)`` (the viewer draws at most 5 times a second)."""
    deadline = time.monotonic() + timeout_s
    image = shot(page, tmp_path, name)
    while not done(image) and time.monotonic() < deadline:
        page.wait_for_timeout(300)
        image = shot(page, tmp_path, name)
    return image


def history_rows(page, text: str) -> int:
    """Rows of the guide panel's history that quote ``text``."""
    return page.get_by_text(f"\u201c{text}\u201d", exact=False).count()


def test_scene_fills_in_and_typed_words_reach_the_engine(tmp_path: Path) -> None:
    from concurrent.futures import ThreadPoolExecutor

    with (
        serve_tour("stata_floor1", particles=3, log_path=tmp_path / "serve.log") as served,
        playwright.sync_playwright() as p,
    ):
        # Back to before the tour's first message: nothing mapped, an empty scene.
        served.control("pause")
        start_t = served.info()["t_span"][0]
        assert served.control("seek", t=start_t - 1.0)["nodes"] == 0
        browser = p.chromium.launch(
            executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS), headless=True
        )
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(served.viser)
        page.wait_for_selector("canvas", timeout=30_000)
        dismiss_notifications(page)
        empty = settle(page, tmp_path, "empty", lambda image: drawn(image).mean() < 0.01)
        assert drawn(empty).mean() < 0.01, f"the empty scene shows {drawn(empty).mean():.1%}"

        served.control("speed", factor=10)
        served.control("play")
        wait_for(lambda: served.info()["nodes"] >= 20, 60, "20 nodes", served)
        mapped = settle(page, tmp_path, "mapped", lambda image: changed(empty, image) > 0.2)
        # Grid, nodes, edges and pies cover much of the map area (about half at 20 nodes);
        # occupied cells are black.
        assert changed(empty, mapped) > 0.2, f"only {changed(empty, mapped):.1%} changed"
        walls = lambda image: float((map_area(image).max(axis=2) < 60).mean())  # noqa: E731
        assert walls(empty) < 0.0005 and walls(mapped) > 0.002, (walls(empty), walls(mapped))

        before = history_rows(page, TEXT)
        with ThreadPoolExecutor(1) as pool:
            heard = pool.submit(first_utterance, served.socket_url("events"), TEXT, 20)
            time.sleep(0.5)  # subscribed before the words are sent
            box = say_box(page)
            box.fill(TEXT)
            page.wait_for_timeout(300)  # viser sends the box's value before the click
            page.get_by_role("button", name="Send", exact=True).click()
            event = heard.result()
        assert event is not None, (
            f"no 'received' utterance event for {TEXT!r}:\n{served.log_tail()}"
        )
        assert event["session"] == served.session_id and event["t"] >= 0
        playwright.expect(box).to_have_value("", timeout=5_000)  # the panel took the words
        # The round trip: the words come back to the browser in the history panel.
        wait_for(lambda: history_rows(page, TEXT) > before, 15, "the history row", served)
        shot(page, tmp_path, "said")
        browser.close()

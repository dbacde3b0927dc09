"""The reviewer's workbench in Chromium against a real ``semantic-maps serve``: the baseline
drawn beside the semantic map (both panes render: pixel differences), the timeline strip,
an outcome row that comes from the session's events, and the screenshots the issue names.

Screenshots go to the test's folder and to /tmp/browser_<name>.png.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from tests.benchmarks.served_tour import CHROMIUM

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason=f"{CHROMIUM} is missing")
playwright = pytest.importorskip("playwright.sync_api", reason="playwright is missing")
cv2 = pytest.importorskip("cv2")

from tests.browser.pages import (  # noqa: E402
    MAP_SHARE,
    changed,
    choose,
    dismiss_notifications,
    field,
    launch,
    open_page,
    shot,
    tab,
    text_of,
    wait_for,
)
from tests.browser.served import serve  # noqa: E402

OUTCOME = re.compile(r"“This is the lobby” (labelled|waiting to ground|grounded|not understood)")


def _drawn_share(image: np.ndarray) -> float:
    """Share of ``image`` differing from its median colour (the empty canvas)."""
    area = image.astype(np.int16)
    background = np.median(area.reshape(-1, 3), axis=0)
    return float((np.abs(area - background).max(axis=2) > 40).mean())


def test_the_baseline_beside_the_map_and_the_timeline(tmp_path: Path) -> None:
    with serve(tmp_path / "serve.log", tokens=False) as served, playwright.sync_playwright() as p:
        sid = served.sessions()[0]["id"]
        served.control(sid, "speed", factor=16)
        wait_for(lambda: served.info(sid)["nodes"] >= 15, 120, "15 nodes", served.log_tail)
        served.control(sid, "pause")
        browser = launch(p)
        page = open_page(browser, served.viser)
        tab(page, "Review")
        page.wait_for_timeout(1500)
        dismiss_notifications(page)  # the software-WebGL toast, if it came late
        single = shot(page, tmp_path, "review_single")
        choose(page, "Beside it", "baseline")
        page.wait_for_timeout(2500)  # renders, and the camera reframed onto both maps
        double = shot(page, tmp_path, "review_side_by_side")
        width = int(double.shape[1] * MAP_SHARE)
        left, right = double[:, : width // 2], double[:, width // 2 : width]
        assert _drawn_share(left) > 0.03 and _drawn_share(right) > 0.03, (
            _drawn_share(left),
            _drawn_share(right),
        )
        assert changed(single, double) > 0.05  # a second map appeared, the view reframed
        # Hiding the grid changes both panes.
        page.get_by_text("Layers", exact=True).click()
        page.get_by_role("checkbox", name="grid").click()
        page.wait_for_timeout(1500)
        no_grid = shot(page, tmp_path, "review_no_grid")
        for part in (slice(0, width // 2), slice(width // 2, width)):
            moved = np.abs(no_grid[:, part].astype(np.int16) - double[:, part]).max(axis=2) > 40
            assert moved.mean() > 0.01
        page.get_by_role("checkbox", name="grid").click()

        # The timeline, then the guide's words while playing: the outcome row comes.
        tab(page, "Replay")
        wait_for(lambda: "loop closures" in text_of(page), 5, "the timeline's caption")
        assert page.locator("svg[aria-label=timeline]").count() == 1
        shot(page, tmp_path, "timeline")
        served.control(sid, "speed", factor=1)
        served.control(sid, "play")
        tab(page, "Guide")
        box = field(page, "Say")
        box.fill("This is the lobby")
        box.press("Enter")
        wait_for(lambda: OUTCOME.search(text_of(page)), 30, "the outcome row", served.log_tail)
        shot(page, tmp_path, "guide_view")
        page.get_by_role("button", name="Undo my last words", exact=True).click()
        wait_for(lambda: "“This is the lobby” undone" in text_of(page), 15, "the undone row")
        page.set_viewport_size({"width": 1024, "height": 768})
        tab(page, "Review")
        page.wait_for_timeout(2500)
        narrow = shot(page, tmp_path, "review_1024")
        assert narrow.shape[:2] == (768, 1024) and _drawn_share(narrow[:, :600]) > 0.03
        browser.close()

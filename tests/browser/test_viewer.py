"""The served viewer in real browsers, without tokens (the local demo): every browser has
its own view, and a guide's words get an answer at once.

Runs ``semantic-maps serve`` (a subprocess on free ports, 3 particles) and drives headless
Chromium through Playwright. Needs ``/usr/bin/chromium`` (CI installs it; ``.ci/run``).
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from tests.benchmarks.served_tour import CHROMIUM

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason=f"{CHROMIUM} is missing: the browser test needs Chromium (apt-get install chromium)",
)
playwright = pytest.importorskip(
    "playwright.sync_api", reason="playwright is missing: pip install -e '.[dev]'"
)
cv2 = pytest.importorskip("cv2")

from tests.browser.pages import (  # noqa: E402
    changed,
    choose,
    drawn,
    field,
    history_rows,
    launch,
    open_page,
    shot,
    tab,
    text_of,
    wait_for,
)
from tests.browser.served import serve  # noqa: E402

TEXT = "This is the gym"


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


def test_two_browsers_have_their_own_views_and_the_guide_gets_answers(tmp_path: Path) -> None:
    with serve(tmp_path / "serve.log", tokens=False) as served, playwright.sync_playwright() as p:
        sid = served.sessions()[0]["id"]
        served.control(sid, "speed", factor=16)
        wait_for(lambda: served.info(sid)["nodes"] >= 12, 90, "12 nodes", served.log_tail)
        served.control(sid, "pause")
        browser = launch(p)
        a, b = open_page(browser, served.viser), open_page(browser, served.viser)

        # A looks at the baseline's particle 2 and a route; B is left alone.
        tab(a, "Review")
        tab(b, "Review")
        before_b = shot(b, tmp_path, "b_before")
        choose(a, "Run", "baseline")
        choose(a, "Particle", "2")
        field(a, "Route to").fill("Elevator Lobby")
        a.get_by_role("button", name="Show route", exact=True).click()
        wait_for(lambda: "m to “Elevator Lobby”" in text_of(a), 5, "the route")
        a.wait_for_timeout(1000)  # a few renders
        image_a, image_b = shot(a, tmp_path, "a_baseline"), shot(b, tmp_path, "b_semantic")
        expect = playwright.expect
        expect(field(b, "Run")).to_have_value("semantic")
        expect(field(b, "Particle")).to_have_value("top")
        expect(field(b, "Route to")).to_have_value("")
        assert drawn(image_a) > 0.1 and drawn(image_b) > 0.1, (drawn(image_a), drawn(image_b))
        assert changed(before_b, image_b) < 0.01  # B's map did not move
        assert changed(image_a, image_b) > 0.002  # A's route is drawn for A only

        # Enter sends; the row shows within a second; the words reach the engine.
        tab(a, "Guide")
        tab(b, "Guide")
        box = field(a, "Say")
        with ThreadPoolExecutor(1) as pool:
            heard = pool.submit(first_utterance, served.events_url(sid), TEXT, 20)
            time.sleep(0.5)  # subscribed before the words are sent
            box.fill(TEXT)
            sent = time.monotonic()
            box.press("Enter")
            wait_for(lambda: history_rows(a, TEXT) > 0, 5, "the acknowledgement row")
            ack_s = time.monotonic() - sent
            event = heard.result()
        assert ack_s < 1.0, f"the row took {ack_s:.2f} s"
        assert event is not None and event["session"] == sid, served.log_tail()
        expect(box).to_have_value("")
        expect(field(b, "Say")).to_have_value("")
        assert history_rows(b, TEXT) <= history_rows(a, TEXT)
        shot(a, tmp_path, "guide_view")

        # Too long: refused with a message, never sent.
        flood = " ".join(["kitchen near the big window"] * 20)
        box.fill(flood)
        box.press("Enter")
        wait_for(lambda: f"too long: {len(flood)} characters" in text_of(a), 3, "the refusal")
        print(f"acknowledgement row {1000 * ack_s:.0f} ms after Enter")

        # A second session without a baseline: B switches to it; its legend and inspector
        # are its own, and the baseline run says there is none.
        other = served.call(
            "POST",
            "/api/sessions",
            body=json.dumps(
                {"tour": "corridors", "play": True, "speed": 16, "baseline": False}
            ).encode(),
        )
        wait_for(lambda: served.info(other["id"])["nodes"] >= 1, 60, "a corridors node")
        wait_for(lambda: "elevator lobby" in text_of(b), 5, "stata's legend")
        choose(b, "Session", other["id"])
        wait_for(lambda: "elevator lobby" not in text_of(b), 5, "the legend to reset", b.content)
        tab(b, "Review")  # the Run choice offers only the runs this session has
        field(b, "Run").click()
        options = b.get_by_role("option")
        wait_for(lambda: options.count() > 0, 5, "the run options")
        assert options.all_inner_texts() == ["semantic"], options.all_inner_texts()
        b.keyboard.press("Escape")
        assert "elevator lobby" in text_of(a)  # A still looks at stata
        shot(b, tmp_path, "b_corridors_baseline")

        # A 1024-px window: the camera reframes the map left of the panel (measured width).
        a.set_viewport_size({"width": 1024, "height": 768})
        tab(a, "Guide")
        a.wait_for_timeout(2000)
        narrow = shot(a, tmp_path, "narrow_1024")
        assert narrow.shape[:2] == (768, 1024) and drawn(narrow) > 0.05
        # Reframed for this canvas: the map no longer runs off its left edge.
        left_edge = narrow[:, :4].astype(np.int16)
        assert float((np.abs(left_edge - 255).max(axis=2) > 40).mean()) < 0.02
        browser.close()

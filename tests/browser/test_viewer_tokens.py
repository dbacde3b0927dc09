"""The viewer behind the API's tokens: signed-out browsers and raw websocket clients get
nothing to drive; a reviewer looks; a guide (signed in through ``/viewer``) speaks; and a
slider value outside its range is clamped by the server whatever the client sends.
"""

from __future__ import annotations

import json
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from tests.benchmarks.served_tour import CHROMIUM

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason=f"{CHROMIUM} is missing: the browser test needs Chromium (apt-get install chromium)",
)
playwright = pytest.importorskip(
    "playwright.sync_api", reason="playwright is missing: pip install -e '.[dev]'"
)
pytest.importorskip("cv2")

from tests.browser.pages import field, history_rows, launch, open_page, shot, tab, text_of, wait_for  # noqa: E402,E501
from tests.browser.raw_viser import open_raw  # noqa: E402
from tests.browser.served import GUIDE, REVIEWER, serve  # noqa: E402

CONTROL_LABELS = {"Say", "Send", "Speed (x)", "Position", "Replay", "Run", "Particle"}


class Utterances:
    """Every utterance event of a session while it runs (a background subscriber)."""

    def __init__(self, url: str) -> None:
        from websockets.sync.client import connect

        self.texts: list[str] = []
        self._socket = connect(url, max_size=None)
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        try:
            for raw in self._socket:
                event = json.loads(raw)
                if event.get("type") == "utterance":
                    self.texts.append(event["text"])
        except Exception:  # noqa: BLE001 - the socket closed
            return

    def close(self) -> None:
        self._socket.close()


def test_the_viewer_is_behind_the_tokens(tmp_path: Path) -> None:
    with serve(tmp_path / "serve.log") as served, playwright.sync_playwright() as p:
        sid = served.sessions()[0]["id"]
        served.control(sid, "pause")
        served.control(sid, "speed", factor=2)
        before = served.info(sid)
        heard = Utterances(served.events_url(sid))

        # A raw client without a token is given no control; hostile values change nothing.
        raw = open_raw(served.viser)
        raw.pump(3.0)
        assert "Token" in raw.labels() and not raw.labels() & CONTROL_LABELS, raw.labels()
        raw.attack_everything("this is the gym")
        # ...nor with the guide's cookie from another site's page.
        foreign = open_raw(
            served.viser,
            {"Origin": "http://evil.example", "Cookie": f"semantic_maps_token={GUIDE}"},
        )
        foreign.pump(3.0)
        assert not foreign.labels() & CONTROL_LABELS and "Token" not in foreign.labels()
        foreign.attack_everything("this is the gym")
        time.sleep(2.0)
        after = served.info(sid)
        assert (
            (after["state"], after["speed"])
            == (before["state"], before["speed"])
            == (
                "paused",
                2.0,
            )
        )
        assert "this is the gym" not in heard.texts

        # A guide's client (the cookie, no Origin: a script holding the token) gets the
        # controls, and a speed of 1e-300 becomes the slider's least, 0.25x.
        guide = open_raw(served.viser, {"Cookie": f"semantic_maps_token={GUIDE}"})
        guide.pump(3.0)
        assert {"Say", "Speed (x)"} <= guide.labels()
        guide.set_value(guide.uuid_of("Speed (x)"), 1e-300)
        wait_for(lambda: served.info(sid)["speed"] == 0.25, 5, "the clamped speed")
        for client in (raw, foreign, guide):
            client.socket.close()

        browser = launch(p)
        # Signed out: a token box and nothing else.
        page = open_page(browser, served.viser, wait_for="Token")
        assert "Signed out" in text_of(page) and "Session" not in text_of(page)
        shot(page, tmp_path, "signed_out")
        # A reviewer who types the token: the map and the review panel, no Say, no buttons.
        field(page, "Token").fill(REVIEWER)
        field(page, "Token").press("Enter")
        wait_for(lambda: "Signed in as reviewer" in text_of(page), 5, "the reviewer")
        tab(page, "Review")
        assert page.get_by_role("tab", name="Guide").count() == 0
        tab(page, "Replay")
        assert page.get_by_role("button", name="Play").count() == 0
        shot(page, tmp_path, "reviewer")

        # The sign-in page of the API: a wrong token is refused, the guide's opens the viewer.
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(
                urllib.request.Request(f"{served.api}/viewer", b"token=wrong", method="POST")
            )
        assert refused.value.code == 401
        guide_page = browser.new_context().new_page()
        guide_page.goto(f"{served.api}/viewer#token={GUIDE}")
        guide_page.wait_for_url(f"{served.viser}/**", timeout=15_000)
        guide_page.get_by_text("Signed in as guide", exact=False).wait_for(timeout=30_000)
        box = field(guide_page, "Say")
        box.fill("This is the lab")
        box.press("Enter")
        wait_for(lambda: history_rows(guide_page, "This is the lab") > 0, 2, "the row")
        wait_for(lambda: "This is the lab" in heard.texts, 10, "the utterance event")
        shot(guide_page, tmp_path, "guide_signed_in")
        heard.close()
        browser.close()

"""The guide page in Chromium with a fake microphone playing a synthesized WAV file: the
speech streams into a live session over the speech socket and the labelled event arrives.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from core.speech.audio import write_wav
from core.speech.synthesis import speak
from tests.benchmarks.served_tour import CHROMIUM, CHROMIUM_ARGS, ROOT, free_port
from tests.server.conftest import stata_lines
from tests.speech.conftest import needs_synthesis

pytestmark = [
    needs_synthesis,
    pytest.mark.skipif(not CHROMIUM.exists(), reason=f"no Chromium at {CHROMIUM}"),
]
playwright = pytest.importorskip("playwright.sync_api", reason="playwright not installed")
websockets_sync = pytest.importorskip("websockets.sync.client")

SAID = "this is the copy room"
SERVER = (
    "import sys, uvicorn\n"
    "from app.server.factory import create_app\n"
    "from app.settings import Settings\n"
    "settings = Settings(particles=3, sessions_dir=sys.argv[2], snapshot_interval_s=0)\n"
    "uvicorn.run(create_app(settings), host='127.0.0.1', port=int(sys.argv[1]))\n"
)


def _call(base: str, method: str, path: str, body: dict | None = None) -> dict:
    data = json.dumps(body).encode() if body is not None else None
    request = urllib.request.Request(
        base + path, data, {"Content-Type": "application/json"}, method=method
    )
    with urllib.request.urlopen(request, timeout=30) as response:
        return json.loads(response.read())


def _wait_up(base: str, process: subprocess.Popen, log: Path) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"server exited:\n{log.read_text()[-2000:]}")
        try:
            urllib.request.urlopen(base + "/guide", timeout=2).close()
            return
        except OSError:
            time.sleep(0.2)
    raise RuntimeError(f"server did not come up:\n{log.read_text()[-2000:]}")


def test_fake_microphone_speech_labels_a_place(tmp_path: Path) -> None:
    # Chromium loops the clip from wherever it is when the microphone opens: hands-free
    # mode waits for a moment of quiet, so it hears the sentence whole on its next round
    speech = speak(SAID, "en-us", 150)
    clip = tmp_path / "guide.wav"
    write_wav(clip, bytes(32_000) + speech + bytes(32_000 * 3))
    port = free_port()
    base, log = f"http://127.0.0.1:{port}", tmp_path / "server.log"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    for name in ("SEMANTIC_MAPS_GUIDE_TOKEN", "SEMANTIC_MAPS_REVIEWER_TOKEN"):
        env.pop(name, None)
    with open(log, "wb") as out:
        command = [sys.executable, "-c", SERVER, str(port), str(tmp_path / "sessions")]
        process = subprocess.Popen(command, cwd=ROOT, env=env, stdout=out, stderr=out)
    try:
        _wait_up(base, process, log)
        header, lines = stata_lines(800)
        sid = _call(base, "POST", "/api/sessions", {"header": header})["id"]
        robot = websockets_sync.connect(f"ws://127.0.0.1:{port}/ws/sessions/{sid}/input")
        for line in lines[:400]:
            robot.send(line)
        args = [
            *CHROMIUM_ARGS,
            "--use-fake-ui-for-media-stream",
            "--use-fake-device-for-media-stream",
            f"--use-file-for-fake-audio-capture={clip}",
        ]
        with playwright.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=args, headless=True)
            page = browser.new_page()
            page.goto(f"{base}/guide?session={sid}")
            page.get_by_text("ready: hold to talk").wait_for(timeout=30_000)
            page.get_by_label("hands-free", exact=False).check()
            page.locator("#alternatives li").first.wait_for(timeout=60_000)
            heard = page.locator("#alternatives li.chosen").inner_text()
            assert heard.startswith(f"{SAID} ("), heard
            assert page.locator("#parse").inner_text() == "here is copy room"
            page.get_by_label("hands-free", exact=False).uncheck()  # no second round
            page.get_by_role("button", name="Apply").click()
            page.get_by_text(f"applied: {SAID}", exact=False).wait_for(timeout=30_000)
            for line in lines[400:]:
                robot.send(line)
            labelled = page.locator("#events li[data-status='labelled']", has_text=SAID)
            labelled.wait_for(timeout=120_000)
            browser.close()
        robot.close()
    finally:
        process.terminate()
        process.wait(15)

"""What the browser tests do to a viewer page: open it, find its widgets, take screenshots.

Each page gets its own browser context (its own cookies), as two people's browsers would.
Screenshots are kept in the test's folder and copied to /tmp/browser_<name>.png.
"""

from __future__ import annotations

import re
import shutil
import time
from pathlib import Path

import numpy as np
from playwright.sync_api import Error as _PlaywrightError

from tests.benchmarks.served_tour import CHROMIUM, CHROMIUM_ARGS

VIEWPORT = {"width": 1280, "height": 800}
MAP_SHARE = 0.65  # the GUI panel floats over the right of the canvas; compare left of it


def launch(playwright):
    return playwright.chromium.launch(
        executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS), headless=True
    )


def open_page(browser, url: str, viewport: dict | None = None, wait_for: str | None = "Session"):
    """A fresh context and page on ``url``, the WebGL toast closed; waits for ``wait_for``."""
    context = browser.new_context(viewport=viewport or VIEWPORT)
    page = context.new_page()
    page.goto(url)
    page.wait_for_selector("canvas", timeout=30_000)
    if wait_for:
        page.get_by_text(wait_for, exact=True).first.wait_for(timeout=30_000)
    dismiss_notifications(page)
    return page


def dismiss_notifications(page) -> None:
    """viser warns about software WebGL in a toast over the map: close it."""
    close = page.locator("button.mantine-Notification-closeButton")
    for i in reversed(range(close.count())):
        try:
            close.nth(i).click(timeout=5_000)
        except _PlaywrightError:  # it closed itself meanwhile, or it is sliding
            pass


def field(page, label: str):
    """The input of the viser row labelled ``label`` (a text input's label is not tied to
    its input's id): the innermost row holding that label, its visible input."""
    exact = re.compile(rf"^\s*{re.escape(label)}\s*$")
    row = page.locator("div.mantine-Flex-root").filter(has=page.locator("label", has_text=exact))
    return row.last.locator("input:not([type=hidden])").first


def tab(page, name: str) -> None:
    page.get_by_role("tab", name=name, exact=True).click()


def choose(page, label: str, option: str) -> None:
    """Pick ``option`` in the dropdown labelled ``label``."""
    field(page, label).click()
    page.get_by_role("option", name=option, exact=True).click()


def history_rows(page, text: str) -> int:
    """Rows of the guide panel's history that quote ``text``."""
    return page.get_by_text(f"\u201c{text}\u201d", exact=False).count()


def shot(page, folder: Path, name: str) -> np.ndarray:
    import cv2

    path = folder / f"browser_{name}.png"
    png = page.screenshot(path=str(path))
    shutil.copy(path, f"/tmp/browser_{name}.png")
    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert image is not None
    return image


def map_area(image: np.ndarray) -> np.ndarray:
    return image[:, : int(image.shape[1] * MAP_SHARE)].astype(np.int16)


def drawn(image: np.ndarray) -> float:
    """Share of the map area that differs from its background (the median colour)."""
    area = map_area(image)
    background = np.median(area.reshape(-1, 3), axis=0)
    return float((np.abs(area - background).max(axis=2) > 40).mean())


def changed(a: np.ndarray, b: np.ndarray) -> float:
    """Share of the map area whose colour changed noticeably from ``a`` to ``b``."""
    return float((np.abs(map_area(a) - map_area(b)).max(axis=2) > 40).mean())


def wait_for(predicate, timeout_s: float, what: str, log=lambda: "", step_s: float = 0.1):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(step_s)
    raise AssertionError(f"timed out after {timeout_s:.1f} s waiting for {what}\n{log()}")


def text_of(page) -> str:
    return re.sub(r"\s+", " ", page.locator("body").inner_text())

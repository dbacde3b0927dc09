"""The viser Guide tab's link to the microphone page: the API's address, the session's id,
never a token (the page asks for it)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import viser

from frontend.panels import GuidePanel, microphone_html
from tests.server.test_restart import free_port


def test_the_link_names_the_session_on_the_apis_address() -> None:
    link = microphone_html("https://guide.example:8000/", "a1b2c3")
    assert "href='https://guide.example:8000/guide?session=a1b2c3'" in link
    assert "token" not in link
    hostile = microphone_html("http://h:1", "x'><script>&")
    assert "<script>" not in hostile and "session=x%27%3E%3Cscript%3E%26" in hostile
    assert "<a " not in microphone_html("http://h:1", None)
    assert "<a " not in microphone_html(None, "a1b2c3")


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield server
    server.stop()


def test_the_guide_tab_follows_the_session(server: viser.ViserServer) -> None:
    panel = GuidePanel(server.gui, lambda _text: None, lambda _t, _r: None, "http://h:8000")
    assert "<a " not in panel.microphone.content
    panel.show_session("s1")
    assert "http://h:8000/guide?session=s1" in panel.microphone.content
    panel.show_session("s2")
    assert "session=s2" in panel.microphone.content and "session=s1" not in panel.microphone.content

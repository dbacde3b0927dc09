"""The API's pages work offline: ``/docs`` and ``/redoc`` load only packaged assets from
this server, and ``/`` leads to the viewer; the Guide tab links the microphone page on the
API's address as the browser reaches it."""

from __future__ import annotations

import re

from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.settings import Settings
from frontend.access import Handshake, api_base_of
from frontend.panels import GuidePanel

# Any absolute URL in an attribute or a string: a page that names one loads it from outside.
EXTERNAL = re.compile(r"""(?:src|href)\s*=\s*["']?(?:https?:)?//|url\(\s*["']?(?:https?:)?//""")


def _assets(page: str) -> list[str]:
    return re.findall(r"""(?:src|href)\s*=\s*["']([^"']+)["']""", page)


def test_docs_and_redoc_reference_no_external_url():
    with TestClient(create_app(Settings()), follow_redirects=False) as client:
        for path in ("/docs", "/redoc"):
            page = client.get(path)
            assert page.status_code == 200, path
            assert not EXTERNAL.search(page.text), (path, page.text)
            assert "cdn" not in page.text.lower(), path
            assets = _assets(page.text) + re.findall(r"""url:\s*['"]([^'"]+)['"]""", page.text)
            assert assets, path
            for asset in assets:
                assert asset.startswith("/"), (path, asset)
                loaded = client.get(asset)
                assert loaded.status_code == 200 and len(loaded.content) > 100, (path, asset)
        assert client.get("/").headers["location"] == "/viewer"


def test_the_api_base_is_the_host_the_browser_reached():
    assert api_base_of(Handshake(host="lab-pc:8080"), "http", 8000) == "http://lab-pc:8000"
    assert api_base_of(Handshake(host="[::1]:8080"), "https", 8443) == "https://[::1]:8443"
    assert api_base_of(Handshake(host=None), "http", 8000) is None
    assert api_base_of(Handshake(host="lab-pc:8080"), "http", None) is None


def test_the_guide_tab_links_its_session_on_the_api(server, early):
    from app.session.scene import SceneUpdate
    from frontend import ViewerCallbacks
    from frontend.sink import ViewerSink

    sink = ViewerSink(server, ViewerCallbacks(api_port=8000, api_scheme="https"))
    try:
        view = sink.add_view(1, server.gui, server.scene, handshake=Handshake(host="h:9000"))
        assert isinstance(view.guide, GuidePanel)
        sink.render_now()
        assert "<a " not in view.guide.microphone.content  # no session yet: no link
        sink.publish(SceneUpdate("s1", early.snapshot))
        sink.render_now()
        assert "https://h:8000/guide?session=s1" in view.guide.microphone.content
        sink.publish(SceneUpdate("s2", early.snapshot))
        view.choices.session = "s2"
        sink.render_now()
        assert "session=s2" in view.guide.microphone.content
    finally:
        sink.close()

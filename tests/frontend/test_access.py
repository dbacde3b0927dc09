"""Access: the viewer's roles come from the API's tokens; foreign pages get none."""

import pytest

from app.settings import Settings
from frontend import ViewerCallbacks, ViewerSink
from frontend.access import Access, Handshake, handshake_from_headers, same_site

SETTINGS = Settings(guide_token="g" * 20, reviewer_token="r" * 20, port=8000, viser_port=8080)
ACCESS = Access(SETTINGS.role_of, SETTINGS.auth_enabled)
HOME = Handshake(origin="http://example.org:8080", host="example.org:8080")


def test_a_handshake_reads_origin_host_and_the_token_cookie():
    headers = {
        "Origin": "http://example.org:8080",
        "Host": "example.org:8080",
        "Cookie": "theme=dark; semantic_maps_token=abc123",
    }
    assert handshake_from_headers(headers) == Handshake(
        "http://example.org:8080", "example.org:8080", "abc123"
    )
    assert handshake_from_headers({"Cookie": 'broken="x'}).cookie_token is None
    assert handshake_from_headers({}) == Handshake()


@pytest.mark.parametrize(
    ("origin", "host", "ours"),
    [
        ("http://example.org:8080", "example.org:8080", True),
        ("http://example.org:8000", "example.org:8080", True),  # the API's page
        ("https://example.org", "example.org", True),  # behind a proxy keeping Host
        ("http://localhost:18080", "localhost:18080", True),  # a mapped Docker port
        ("http://evil.example:8080", "example.org:8080", False),
        ("http://example.org.evil.example", "example.org:8080", False),
        ("null", "example.org:8080", False),
        ("file://", "example.org:8080", False),
        (None, "example.org:8080", True),  # no Origin: not a browser page
    ],
)
def test_same_site_is_the_host_connected_to(origin, host, ours):
    assert same_site(Handshake(origin, host)) is ours


def test_roles_follow_the_tokens():
    assert ACCESS.first_role(HOME) is None
    assert ACCESS.first_role(Handshake(HOME.origin, HOME.host, "g" * 20)) == "guide"
    assert ACCESS.first_role(Handshake(HOME.origin, HOME.host, "wrong")) is None
    assert ACCESS.sign_in(HOME, " " + "r" * 20 + "\n") == "reviewer"
    assert ACCESS.sign_in(HOME, "nope") is None and ACCESS.sign_in(HOME, "") is None
    foreign = Handshake("http://evil.example", "example.org:8080", "g" * 20)
    assert ACCESS.first_role(foreign) is None and ACCESS.sign_in(foreign, "g" * 20) is None
    open_demo = Access(Settings().role_of, False)
    assert open_demo.first_role(HOME) == "guide"
    assert open_demo.first_role(foreign) is None  # a page elsewhere cannot drive the demo


def test_a_browser_gets_the_panels_of_its_role(server, later):
    from app.session.scene import SceneUpdate

    sink = ViewerSink(server, ViewerCallbacks(), access=ACCESS)
    try:
        view = sink.add_view(1, server.gui, server.scene, handshake=HOME)
        sink.publish(SceneUpdate("tour", later.snapshot, None, ()))
        sink.render_now()
        assert view.role is None and view.guide is None and view.review is None
        assert view.scene.registry()["nodes"] == 0  # signed out: no map either
        view.sign_in.token.value = "wrong"
        view.sign_in._submit(view._token)
        assert view.role is None and "not valid" in view.sign_in.status.content
        view.sign_in.token.value = "r" * 20
        view.sign_in._submit(view._token)
        sink.render_now()
        assert view.role == "reviewer" and view.review is not None and view.guide is None
        assert view.replay.controls is None and view.replay.seek is None
        assert view.scene.registry()["nodes"] == len(later.snapshot.top.nodes)
        view.sign_in.token.value = "g" * 20
        view.sign_in._submit(view._token)
        assert view.role == "guide" and view.guide is not None
        assert view.replay.controls is not None
    finally:
        sink.close()

"""``/``, ``/viewer`` and ``/healthz``: the way into the viser viewer, and a liveness probe.

``/`` sends a browser to ``/viewer``. Without tokens ``/viewer`` redirects to the viser
port on the same host. With tokens it is a sign-in page: the token (typed, or in the link's
``#token=`` fragment, which never reaches a request line or an access log) is POSTed back;
a valid one becomes the ``semantic_maps_token`` cookie (HttpOnly, SameSite=Strict) and the
browser goes on to the viewer. Cookies belong to a host, not a port, so the viewer's
websocket handshake carries it and ``frontend.access`` grants the token's role. A POST from
another site's page is refused (403).

``export_files`` makes the viewer's export downloads with the REST exports' own code
(``app.server.exports``, ``core.formats``) on the session's worker; ``serve`` hands it to
the viewer as ``ViewerCallbacks.on_export``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any, cast, get_args
from urllib.parse import parse_qs, urlsplit

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app.server import exports, worker
from app.server.auth import SettingsDep
from app.session.driver import ReplayDriver
from app.session.errors import SessionConflict
from app.session.session import Session
from core.config import Mode
from core.formats import ros_map
from core.mapping.engine import Engine

COOKIE = "semantic_maps_token"  # frontend.access.COOKIE: the viewer reads this name
COOKIE_MAX_AGE_S = 12 * 3600
MAX_FORM_BYTES = 4096

router = APIRouter(include_in_schema=False)

PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>semantic maps: open the viewer</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 32em; margin: 4em auto; padding: 0 1em; }}
input {{ width: 100%; padding: 0.4em; font-size: 1em; }}
button {{ margin-top: 0.8em; padding: 0.4em 1.2em; font-size: 1em; }}
.error {{ color: #d62728; }} .note {{ color: #555; font-size: 0.9em; }}
</style></head><body>
<h1>Semantic maps viewer</h1>
<p>This server needs a token: the guide's (speak and control the replay) or the
reviewer's (look only).</p>{error}
<form id="sign-in" method="post" action="/viewer">
<label for="token">Token</label>
<input id="token" name="token" type="password" autocomplete="current-password" required>
<button type="submit">Open the viewer</button></form>
<p class="note">A link <code>/viewer#token=…</code> signs in at once; the part after
<code>#</code> is never sent in a URL.</p>
<script>
const token = new URLSearchParams(window.location.hash.slice(1)).get("token");
if (token) {{
  history.replaceState(null, "", window.location.pathname);
  document.getElementById("token").value = token;
  document.getElementById("sign-in").submit();
}}
</script></body></html>"""


def viewer_url(request: Request, viser_port: int) -> str:
    """The viser viewer on the host this request came to."""
    host = request.url.hostname or "127.0.0.1"
    host = f"[{host}]" if ":" in host else host
    return f"{request.url.scheme}://{host}:{viser_port}/"


def same_origin(request: Request) -> bool:
    """A form POST from this host's pages (or with no Origin: not a browser page)."""
    origin = request.headers.get("origin")
    return origin is None or urlsplit(origin).hostname == request.url.hostname


@router.get("/")
async def root() -> RedirectResponse:
    return RedirectResponse("/viewer", status_code=307)


@router.get("/healthz")
async def healthz() -> dict:
    """Liveness: the process answers (no token needed; says nothing about sessions)."""
    return {"status": "ok"}


@router.get("/viewer", response_model=None)
async def viewer(request: Request, settings: SettingsDep) -> Response:
    if not settings.auth_enabled:
        return RedirectResponse(viewer_url(request, settings.viser_port), status_code=307)
    return HTMLResponse(PAGE.format(error=""))


@router.post("/viewer", response_model=None)
async def sign_in(request: Request, settings: SettingsDep) -> Response:
    if not same_origin(request):
        return HTMLResponse(PAGE.format(error=_error("another site's page may not sign in")), 403)
    body = await request.body()
    token = parse_qs(body[:MAX_FORM_BYTES].decode("utf-8", "replace")).get("token", [""])[0]
    if settings.auth_enabled and settings.role_of(token.strip()) is None:
        return HTMLResponse(PAGE.format(error=_error("that token is not valid")), 401)
    response = RedirectResponse(viewer_url(request, settings.viser_port), status_code=303)
    if settings.auth_enabled:
        response.set_cookie(
            COOKIE,
            token.strip(),
            max_age=COOKIE_MAX_AGE_S,
            httponly=True,
            samesite="strict",
            secure=request.url.scheme == "https",
        )
    return response


def _error(text: str) -> str:
    return f"<p class='error'>{text}</p>"


EXPORT_KINDS = ("result", "map", "g2o", "regions")


def export_files(
    session: Session, kind: str, mode: str, timeout_s: float
) -> list[tuple[str, bytes]]:
    """The files of one export of ``session``'s run ``mode``, as the REST routes make them:
    ``result`` (result.json), ``map`` (map.pgm and map.yaml), ``g2o``, ``regions``.

    Blocks until the session's worker answered (at most ``timeout_s``): call it from a
    viewer thread, never the event loop. Refusals are ``SemanticMapsError``s."""
    if mode not in get_args(Mode):
        raise SessionConflict(f"no run called {mode!r}")
    run = cast(Mode, mode)
    stem = f"{session.id}_{run}"

    def on_worker(fn: Callable[[Engine, ReplayDriver], Any]) -> Any:
        future = session.query(lambda driver: fn(worker.engine_of(driver, run), driver))
        return future.result(timeout=timeout_s)

    if kind == "result":
        result = on_worker(
            lambda e, d: exports.result_dict(d.source.name, e, d.source.header, d.truth)
        )
        return [(f"{stem}_result.json", json.dumps(result, indent=1).encode())]
    if kind == "map":
        grid = on_worker(lambda e, d: exports.top_grid(e))
        yaml = ros_map.map_yaml(grid, image=f"{stem}_map.pgm")
        return [(f"{stem}_map.pgm", ros_map.pgm_bytes(grid)), (f"{stem}_map.yaml", yaml.encode())]
    if kind == "g2o":
        return [(f"{stem}_graph.g2o", on_worker(lambda e, d: exports.g2o_text(e)).encode())]
    if kind == "regions":
        regions = exports.regions(worker.published(session, run))
        return [(f"{stem}_regions.json", json.dumps(regions, indent=1).encode())]
    raise SessionConflict(f"no export called {kind!r} (one of {', '.join(EXPORT_KINDS)})")

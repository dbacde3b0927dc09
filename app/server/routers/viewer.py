"""``/``, ``/viewer`` and ``/healthz``: the way into the viser viewer, and a liveness probe.

``/`` sends a browser to ``/viewer``. Without tokens ``/viewer`` redirects to the viser
port on the same host. With tokens it is a sign-in page: the token (typed, or in the link's
``#token=`` fragment, which never reaches a request line or an access log) is POSTed back;
a valid one becomes the ``semantic_maps_token`` cookie (HttpOnly, SameSite=Strict) and the
browser goes on to the viewer. Cookies belong to a host, not a port, so the viewer's
websocket handshake carries it and ``frontend.access`` grants the token's role. A POST from
another site's page is refused (403).
"""

from __future__ import annotations

from urllib.parse import parse_qs, urlsplit

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app.server.auth import SettingsDep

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

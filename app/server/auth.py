"""FastAPI dependencies of the REST routes: who may call, and what they call it on.

``GuideOnly`` and ``ReviewerOrGuide`` check the request's token against the settings (401:
no or unknown token, 403: a reviewer token on a guide action); ``ManagerDep`` is the
lifespan's ``SessionManager`` and ``SessionDep`` the session named by ``{session_id}``
(404 when there is none). Route-level requirements run before the session lookup.

Origin: a browser names the page that sent a request (``Origin``). A state-changing request
(and every API websocket) whose Origin is neither the server's own (its ``Host``) nor in
``Settings.allowed_origins`` is refused with 403, with or without tokens: another site's
page must not act with the guide's cookie-less demo rights or a token it got hold of.
Clients that are not browsers send no Origin and pass.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Annotated
from urllib.parse import urlsplit

from fastapi import Depends, HTTPException
from starlette.requests import HTTPConnection, Request

from app.session.manager import SessionManager
from app.session.session import Session
from app.settings import Role, Settings


def settings_of(connection: HTTPConnection) -> Settings:
    """The settings the app was created with (request or websocket)."""
    return connection.app.state.settings


def manager_of(connection: HTTPConnection) -> SessionManager:
    """The session manager the lifespan built."""
    return connection.app.state.manager


SettingsDep = Annotated[Settings, Depends(settings_of)]
ManagerDep = Annotated[SessionManager, Depends(manager_of)]


def requirement(need: Role) -> Callable[[Request], Awaitable[None]]:
    """A dependency that refuses the request unless its token grants ``need``."""

    async def check(request: Request) -> None:
        settings = settings_of(request)
        denied = None if request.method in SAFE_METHODS else foreign_origin(request, settings)
        token = settings.token_from(request.headers, request.query_params)
        denied = denied or settings.denial(token, need)
        if denied:
            raise HTTPException(status_code=denied[0], detail=denied[1])

    return check


SAFE_METHODS = ("GET", "HEAD", "OPTIONS")
DEFAULT_PORTS = {"http": "80", "https": "443", "ws": "80", "wss": "443"}


def foreign_origin(connection: HTTPConnection, settings: Settings) -> tuple[int, str] | None:
    """(403, why) when the request's ``Origin`` is another site's: neither same-origin
    with its ``Host`` nor in ``settings.allowed_origins``; None when it may call."""
    origin = connection.headers.get("origin")
    if origin is None or origin.rstrip("/") in {o.rstrip("/") for o in settings.allowed_origins}:
        return None
    host = connection.headers.get("host", "").lower()
    netloc, default = urlsplit(origin.lower()).netloc, DEFAULT_PORTS.get(urlsplit(origin).scheme)
    same_host = {netloc}  # with and without the scheme's default port
    if default is not None:
        same_host.add(netloc.removesuffix(f":{default}"))
        same_host |= set() if _has_port(netloc) else {f"{netloc}:{default}"}
    same = bool(netloc) and host in same_host
    if same:
        return None
    return 403, (
        f"origin {origin[:100]} may not call this server: not its own, nor an allowed "
        "origin (serve --allowed-origin)"
    )


def _has_port(netloc: str) -> bool:
    return ":" in netloc.rsplit("]", 1)[-1]


GuideOnly = Depends(requirement("guide"))
ReviewerOrGuide = Depends(requirement("reviewer"))


async def session_of(session_id: str, manager: ManagerDep) -> Session:
    """The session of the path's ``{session_id}``; SessionNotFound (404) if none."""
    return manager.get(session_id)


SessionDep = Annotated[Session, Depends(session_of)]

"""FastAPI dependencies of the REST routes: who may call, and what they call it on.

``GuideOnly`` and ``ReviewerOrGuide`` check the request's token against the settings (401:
no or unknown token, 403: a reviewer token on a guide action); ``ManagerDep`` is the
lifespan's ``SessionManager`` and ``SessionDep`` the session named by ``{session_id}``
(404 when there is none). Route-level requirements run before the session lookup.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Annotated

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
        denied = settings.denial(settings.token_from(request.headers, request.query_params), need)
        if denied:
            raise HTTPException(status_code=denied[0], detail=denied[1])

    return check


GuideOnly = Depends(requirement("guide"))
ReviewerOrGuide = Depends(requirement("reviewer"))


async def session_of(session_id: str, manager: ManagerDep) -> Session:
    """The session of the path's ``{session_id}``; SessionNotFound (404) if none."""
    return manager.get(session_id)


SessionDep = Annotated[Session, Depends(session_of)]

"""The API's one error shape, ``ErrorBody``, and the handlers that answer every refusal
with it: project errors by their type (``STATUS``), HTTP exceptions (auth, unknown paths),
request validation (422, one line and the field errors) and a worker that did not answer in
time (503). ``RESPONSES`` documents them in OpenAPI.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel
from starlette.exceptions import HTTPException
from starlette.routing import Match

from app.server import exports
from app.session.errors import (
    ProtocolError,
    SessionBusy,
    SessionConflict,
    SessionForbidden,
    SessionLimit,
    SessionNotFound,
)
from app.session.tour_sources import UploadError, UploadTooLarge
from core.errors import SemanticMapsError, TourFormatError, UnknownTourError

STATUS = {
    SessionForbidden: 403,
    SessionNotFound: 404,
    UnknownTourError: 404,
    exports.UnknownLabel: 404,
    SessionConflict: 409,
    exports.EmptyMap: 409,
    UploadTooLarge: 413,
    TourFormatError: 422,
    ProtocolError: 422,
    UploadError: 422,
    SessionLimit: 429,
    SessionBusy: 503,
}
CODES = {
    400: "bad_request",
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    405: "method_not_allowed",
    409: "conflict",
    413: "too_large",
    422: "invalid",
    429: "too_many_sessions",
    503: "unavailable",
}


class ErrorBody(BaseModel):
    """Every refusal: a short ``code``, a one-line ``detail``; 422s also list ``errors``."""

    code: str
    detail: str
    errors: list[dict[str, Any]] | None = None


def responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI entries for ``statuses``, each answered with an ``ErrorBody``."""
    return {status: {"model": ErrorBody, "description": CODES[status]} for status in statuses}


READ = responses(401, 404, 422, 503)  # every session route
WRITE = responses(401, 403, 404, 409, 422, 503)


def status_of(error: SemanticMapsError) -> int:
    """The HTTP status of a project error: its most specific entry in STATUS, else 400."""
    return next((code for kind, code in STATUS.items() if isinstance(error, kind)), 400)


def _body(status: int, detail: str, errors: list | None = None) -> JSONResponse:
    body = ErrorBody(code=CODES.get(status, "error"), detail=detail, errors=errors)
    return JSONResponse(body.model_dump(exclude_none=True), status_code=status)


async def project_error(request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, SemanticMapsError)
    return _body(status_of(error), str(error))


async def http_error(request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, HTTPException)
    response = _body(error.status_code, str(error.detail))
    response.headers.update(error.headers or {})
    if error.status_code == 405:
        response.headers["Allow"] = _allowed_methods(request)
    return response


def _allowed_methods(request: Request) -> str:
    """The methods some route takes at this path: FastAPI has a route per method, and
    Starlette's ``Allow`` names only those of the first one that matched the path."""
    routes = request.app.router.routes
    return ", ".join(
        method
        for method in _METHODS
        if any(
            route.matches({**request.scope, "method": method})[0] is Match.FULL for route in routes
        )
    )


_METHODS = ("DELETE", "GET", "HEAD", "OPTIONS", "PATCH", "POST", "PUT")


async def invalid_request(request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, RequestValidationError)
    kept = ("loc", "msg", "type")
    errors = jsonable_encoder([{k: e[k] for k in kept if k in e} for e in error.errors()])
    lines = [f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in errors[:3]]
    return _body(422, "; ".join(lines) or "invalid request", errors)


async def timed_out(request: Request, error: Exception) -> JSONResponse:
    return _body(503, "the session did not answer in time")


def install(app: FastAPI) -> None:
    """Answer every refusal of ``app`` with an ``ErrorBody``."""
    app.exception_handler(SemanticMapsError)(project_error)
    app.exception_handler(HTTPException)(http_error)
    app.exception_handler(RequestValidationError)(invalid_request)
    app.exception_handler(TimeoutError)(timed_out)

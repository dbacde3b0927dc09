"""The API's contract: every status a route can answer is in OpenAPI, every refusal has the
one ``ErrorBody`` shape (422s too), and tokens never reach the access log."""

from __future__ import annotations

import logging

import pytest
from fastapi.testclient import TestClient

from app.server.access_log import RedactTokens
from tests.server.conftest import stata_lines

ERROR_STATUSES = {"401", "403", "404", "409", "413", "422", "429", "503"}


def error_body_ref(response: dict) -> str:
    return response["content"]["application/json"]["schema"]["$ref"]


def test_openapi_lists_each_routes_refusals_with_one_body(client: TestClient) -> None:
    spec = client.get("/openapi.json").json()
    assert set(spec["components"]["schemas"]["ErrorBody"]["required"]) == {"code", "detail"}
    documented = {}
    for path, operations in spec["paths"].items():
        for method, operation in operations.items():
            errors = {code for code in operation["responses"] if code in ERROR_STATUSES}
            documented[(method, path)] = errors
            assert {"401", "503"} <= errors, (method, path)
            for code in errors:
                ref = error_body_ref(operation["responses"][code])
                assert ref == "#/components/schemas/ErrorBody", (method, path, code)
    assert documented[("post", "/api/sessions/upload")] >= {"403", "413", "422", "429"}
    assert documented[("post", "/api/sessions")] >= {"403", "404", "422", "429"}
    assert "403" in documented[("delete", "/api/sessions/{session_id}")]
    assert documented[("post", "/api/sessions/{session_id}/replay/play")] >= {"403", "404", "409"}
    assert "409" in documented[("get", "/api/sessions/{session_id}/export/map.pgm")]
    assert "HTTPValidationError" not in spec["components"]["schemas"]


@pytest.mark.parametrize(
    "method, path, kwargs, status, code",
    [
        ("post", "/api/sessions", {"json": {"tour": 5}}, 422, "invalid"),
        ("post", "/api/sessions", {"json": {"tour": "x", "speed": 1e9}}, 422, "invalid"),
        ("post", "/api/sessions", {"json": {"tour": "no_such_tour"}}, 404, "not_found"),
        ("get", "/api/sessions/nope", {}, 404, "not_found"),
        ("post", "/api/sessions/upload", {"params": {"particles": 0}}, 422, "invalid"),
        ("get", "/api/nothing-here", {}, 404, "not_found"),
        ("put", "/api/sessions", {}, 405, "method_not_allowed"),
    ],
)
def test_every_refusal_has_the_same_shape(
    client: TestClient, method: str, path: str, kwargs: dict, status: int, code: str
) -> None:
    response = client.request(method, path, **kwargs)
    assert response.status_code == status
    body = response.json()
    assert body["code"] == code and isinstance(body["detail"], str) and body["detail"]
    assert set(body) <= {"code", "detail", "errors"}
    if status == 422 and "errors" in body:
        assert all({"loc", "msg", "type"} == set(e) for e in body["errors"])


def test_auth_refusals_have_the_same_shape(secured: TestClient) -> None:
    missing = secured.get("/api/sessions")
    assert (missing.status_code, missing.json()["code"]) == (401, "unauthorized")
    header, _ = stata_lines(0)
    reviewer = {"Authorization": "Bearer r-secret"}
    refused = secured.post("/api/sessions", json={"header": header}, headers=reviewer)
    assert (refused.status_code, refused.json()["code"]) == (403, "forbidden")
    assert "guide token" in refused.json()["detail"]


def test_tokens_are_redacted_from_the_access_log() -> None:
    record = logging.LogRecord(
        "uvicorn.access",
        logging.INFO,
        __file__,
        1,
        '%s - "%s %s HTTP/%s" %d',
        ("127.0.0.1:5", "GET", "/ws/sessions/a/input?x=1&token=s3cret&y=2", "1.1", 101),
        None,
    )
    assert RedactTokens().filter(record)
    assert "s3cret" not in record.getMessage()
    assert "token=REDACTED" in record.getMessage() and "y=2" in record.getMessage()

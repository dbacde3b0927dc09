"""schemathesis against the app's own ``/openapi.json``: requests generated from the schema,
valid and invalid, get no 5xx and only the statuses (and bodies) the schema documents.

The real app with guide and reviewer tokens: every request carries the guide's token, so the
handlers behind the authorization run. Bounded (a few examples per operation, no shrinking
deadline) so that it stays well under a minute on a loaded machine.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
import schemathesis
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, settings
from schemathesis.python.asgi import shutdown_lifespans
from schemathesis.specs.openapi.checks import allow_header_conformance, positive_data_acceptance

from app.server.factory import create_app
from app.settings import Settings

GUIDE = {"Authorization": "Bearer g-secret"}

# Checks left out, each for a rule the schema cannot express (server errors, status codes,
# content types and response bodies are all still checked):
EXCLUDED = [
    # "Schema-valid request rejected": the API has rules across fields (exactly one of `tour` and
    # `header`; `seek` needs `node` or `t`; an upload body must be a tour file), so a request the
    # schema allows is rightly answered 422 (documented, with an ErrorBody).
    positive_data_acceptance,
    # `Allow` on a 405 lists what the server takes at that URL (test below), and the templates
    # overlap: `/api/sessions/upload` is also `/api/sessions/{session_id}` (GET, DELETE), which
    # the check, reading each template alone, calls undocumented.
    allow_header_conformance,
]


# Built at import: schemathesis makes one test per operation from the schema when collecting.
# The schema is the app's own document, the one it serves at /openapi.json (the test below
# fetches it there too), read without a request: a request at import would start
# schemathesis' event-loop thread while the suite collects, and a process running other
# threads may not fork (the forked node-worker tests would run in fresh interpreters).
# The lifespan (the session manager) starts with the first request; the fixture stops it.
DATA = Path(tempfile.mkdtemp(prefix="semantic-maps-fuzz-"))
APP = create_app(
    Settings(
        particles=1,
        data_dir=DATA,
        snapshot_interval_s=0,
        max_sessions=4,
        guide_token="g-secret",
        reviewer_token="r-secret",
    )
)
schema = schemathesis.openapi.from_dict(json.loads(json.dumps(APP.openapi())))  # as served
schema.app, schema.location = APP, "/openapi.json"


@pytest.fixture(scope="module", autouse=True)
def _stop_the_app() -> Iterator[None]:
    yield
    shutdown_lifespans()  # schemathesis started the app's lifespan: stop its session workers
    shutil.rmtree(DATA, ignore_errors=True)


@schema.parametrize()
@settings(
    max_examples=8,
    deadline=None,
    derandomize=True,
    suppress_health_check=list(HealthCheck),
)
def test_api_matches_its_schema(case: schemathesis.Case) -> None:
    response = case.call_and_validate(headers=GUIDE, excluded_checks=EXCLUDED)
    assert response.status_code < 500, response.text


def test_a_405_allows_every_method_of_the_path() -> None:
    """FastAPI has a route per method; ``Allow`` lists them all (Starlette named the first)."""
    response = TestClient(APP).put("/api/sessions/any", headers=GUIDE)
    assert response.status_code == 405
    assert response.headers["Allow"] == "DELETE, GET"
    assert response.json()["code"] == "method_not_allowed"


def test_the_fuzzed_schema_is_the_one_served() -> None:
    response = TestClient(APP).get("/openapi.json")
    assert response.status_code == 200
    assert response.json() == schema.raw_schema

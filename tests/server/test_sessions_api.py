"""``/api/sessions``: create, list, get, delete, upload; the tours folder; the OpenAPI."""

from __future__ import annotations

import gzip
import shutil
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.settings import Settings
from tests.server.conftest import STATA, stata_lines


def test_session_lifecycle(client: TestClient) -> None:
    created = client.post("/api/sessions", json={"tour": "stata_floor1"})
    assert created.status_code == 201, created.text
    info = created.json()
    assert (info["kind"], info["state"], info["nodes"], info["particles"]) == (
        "sample",
        "paused",
        0,
        3,
    )
    assert info["messages_total"] == 8099 and info["t_span"] == [0.0, 269.75]
    assert [s["id"] for s in client.get("/api/sessions").json()] == [info["id"]]
    assert client.get(f"/api/sessions/{info['id']}").json()["tour"] == "stata_floor1"
    assert client.delete(f"/api/sessions/{info['id']}").status_code == 204
    missing = client.get(f"/api/sessions/{info['id']}")
    assert missing.status_code == 404 and info["id"] in missing.json()["detail"]
    assert client.delete(f"/api/sessions/{info['id']}").status_code == 404


@pytest.mark.parametrize(
    "name", ["../stata_floor1", "recipes/stata_floor1", "/etc/passwd", "..", "no_such_tour"]
)
def test_tour_names_stay_inside_the_tours_folder(client: TestClient, name: str) -> None:
    response = client.post("/api/sessions", json={"tour": name})
    assert response.status_code == 404
    assert "stata_floor1" in response.json()["detail"]  # the known tours are listed


def test_the_tours_folder_is_the_one_of_core_tours_samples(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "tours"
    folder.mkdir()
    shutil.copy(STATA, folder / "copied.jsonl.gz")
    monkeypatch.setenv("SEMANTIC_MAPS_TOURS", str(folder))
    settings = Settings(particles=1, sessions_dir=tmp_path / "s")
    assert settings.tours_dir() == folder.resolve()
    with TestClient(create_app(settings)) as client:
        copied = client.post("/api/sessions", json={"tour": "copied"})
        assert copied.status_code == 201 and copied.json()["messages_total"] == 8099
        absent = client.post("/api/sessions", json={"tour": "stata_floor1"})
        assert absent.status_code == 404 and "copied" in absent.json()["detail"]


def test_create_needs_exactly_one_source(client: TestClient) -> None:
    header, _ = stata_lines(0)
    response = client.post("/api/sessions", json={"tour": "stata_floor1", "header": header})
    assert response.status_code == 422
    assert "exactly one of tour" in response.text


def test_upload_is_validated_before_the_session_starts(
    client: TestClient, square_tour: Path, tmp_path: Path
) -> None:
    good = client.post(
        "/api/sessions/upload", params={"name": "square.jsonl.gz"}, content=square_tour.read_bytes()
    )
    assert good.status_code == 201, good.text
    assert good.json()["kind"] == "upload" and good.json()["messages_total"] == 125
    lines = gzip.open(square_tour, "rt").read().splitlines()
    lines[5] = lines[5].replace('"x":', '"x":"oops","_":', 1) if '"x":' in lines[5] else "{]"
    bad = client.post(
        "/api/sessions/upload",
        params={"name": "bad.jsonl"},
        content=("\n".join(lines) + "\n").encode(),
    )
    assert bad.status_code == 422 and bad.json()["detail"].startswith("bad.jsonl:6: ")
    assert len(client.get("/api/sessions").json()) == 1
    uploads = list((tmp_path / "sessions" / "uploads").iterdir())
    assert len(uploads) == 1  # the refused file is gone
    assert client.post("/api/sessions/upload", content=b"").status_code == 422
    named = client.post("/api/sessions/upload", params={"name": "../x"}, content=b"{}")
    assert named.status_code == 422 and "plain file name" in named.json()["detail"]


def test_upload_size_limit(tmp_path: Path, square_tour: Path) -> None:
    settings = Settings(particles=3, sessions_dir=tmp_path / "s", max_upload_bytes=100)
    with TestClient(create_app(settings)) as small:
        response = small.post("/api/sessions/upload", content=square_tour.read_bytes())
    assert response.status_code == 413 and "100 bytes" in response.json()["detail"]


def test_openapi_documents_every_route(client: TestClient) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    routes = {(path, method) for path, methods in paths.items() for method in methods}
    sessions, one = "/api/sessions", "/api/sessions/{session_id}"
    assert routes == {
        (sessions, "get"),
        (sessions, "post"),
        (f"{sessions}/upload", "post"),
        (one, "get"),
        (one, "delete"),
        (f"{one}/utterances/undo", "post"),
        *((f"{one}/replay/{verb}", "post") for verb in ("play", "pause", "step", "seek", "speed")),
        (f"{one}/snapshot", "get"),
        (f"{one}/route", "get"),
        *(
            (f"{one}/export/{name}", "get")
            for name in ("result.json", "map.pgm", "map.yaml", "graph.g2o", "regions.json")
        ),
    }
    upload = paths[f"{sessions}/upload"]["post"]
    assert "application/octet-stream" in upload["requestBody"]["content"]
    assert [p["name"] for p in paths[f"{one}/replay/step"]["post"]["parameters"]] == [
        "session_id",
        "nodes",
    ]

"""The viewer's export downloads are the REST exports: the same bytes for the map pair and
g2o, the same JSON for regions and result, refusals with the REST's reasons; and the undo
button's callback takes back the guide's words (``serve``'s wiring)."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient

from app.cli.serve import viewer_callbacks
from app.server.factory import create_app
from app.settings import Settings
from core.errors import SemanticMapsError
from frontend import ViewerCallbacks


@pytest.fixture(scope="module")
def stepped(tmp_path_factory):
    folder = tmp_path_factory.mktemp("viewer_exports")
    settings = Settings(particles=2, sessions_dir=folder / "sessions", snapshot_interval_s=0)
    with TestClient(create_app(settings)) as client:
        sid = client.post("/api/sessions", json={"tour": "stata_floor1"}).json()["id"]
        assert (
            client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": 8}).status_code == 200
        )
        yield client, sid, viewer_callbacks(client.app.state.manager, ViewerCallbacks)


def test_downloads_match_the_rest_exports(stepped):
    client, sid, callbacks = stepped
    base = f"/api/sessions/{sid}/export"
    pgm, yaml = callbacks.on_export(sid, "map", "semantic")
    assert pgm == (f"{sid}_semantic_map.pgm", client.get(f"{base}/map.pgm").content)
    rest_yaml = client.get(f"{base}/map.yaml").text
    assert yaml[1].decode() == rest_yaml.replace("image: map.pgm", f"image: {pgm[0]}")
    ((name, g2o),) = callbacks.on_export(sid, "g2o", "semantic")
    assert name.endswith("_graph.g2o") and g2o.decode() == client.get(f"{base}/graph.g2o").text
    ((_, regions),) = callbacks.on_export(sid, "regions", "semantic")
    assert json.loads(regions) == client.get(f"{base}/regions.json").json()
    ((_, result),) = callbacks.on_export(sid, "result", "semantic")
    rest = client.get(f"{base}/result.json").json()
    assert json.loads(result).keys() == rest.keys() and json.loads(result)["tour"] == rest["tour"]
    with pytest.raises(SemanticMapsError, match="no labels run"):
        callbacks.on_export(sid, "g2o", "labels")
    with pytest.raises(SemanticMapsError, match="no export called"):
        callbacks.on_export(sid, "pdf", "semantic")


def test_the_undo_button_takes_back_the_last_words(stepped):
    client, sid, callbacks = stepped
    with pytest.raises(SemanticMapsError):
        callbacks.on_undo(sid)  # nothing the guide said yet
    callbacks.on_utterance(sid, "this is the kitchen")
    assert client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": 1}).status_code == 200
    callbacks.on_undo(sid)
    with pytest.raises(SemanticMapsError):
        callbacks.on_undo(sid)  # undone already: nothing left

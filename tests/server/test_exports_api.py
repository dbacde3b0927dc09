"""``/export/*`` and ``/route`` of a session stepped to 12 nodes: the ROS map pair, g2o,
result JSON, regions, routes (the file formats themselves: tests/formats)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient

from app.server.factory import create_app
from app.settings import Settings
from core.formats.ros_map import read_map, read_pgm

NODES = 12


@pytest.fixture(scope="module")
def mapped(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[TestClient, str, Path]]:
    """A client and a stata_floor1 session stepped to NODES nodes."""
    folder = tmp_path_factory.mktemp("exports")
    settings = Settings(particles=3, sessions_dir=folder / "sessions", snapshot_interval_s=0)
    with TestClient(create_app(settings)) as client:
        sid = client.post("/api/sessions", json={"tour": "stata_floor1"}).json()["id"]
        stepped = client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": NODES})
        assert stepped.json()["nodes"] == NODES
        yield client, f"/api/sessions/{sid}", folder


def test_map_pair_is_readable_by_map_server_conventions(mapped) -> None:
    client, base, _ = mapped
    pgm = client.get(f"{base}/export/map.pgm")
    yaml_text = client.get(f"{base}/export/map.yaml").text
    assert pgm.status_code == 200 and pgm.headers["content-type"] == "image/x-portable-graymap"
    for line in [
        "image: map.pgm",
        "resolution: 0.1",
        "negate: 0",
        "occupied_thresh: 0.65",
        "free_thresh: 0.196",
    ]:
        assert line in yaml_text
    grid = read_map(yaml_text, pgm.content)
    assert (grid.cells == 100).sum() > 100 and (grid.cells == 0).sum() > (grid.cells == 100).sum()
    finer = read_pgm(client.get(f"{base}/export/map.pgm", params={"resolution_m": 0.05}).content)
    assert finer.shape[0] > grid.cells.shape[0]
    assert client.get(f"{base}/export/map.pgm", params={"resolution_m": 2}).status_code == 422


def test_g2o_holds_the_top_particles_nodes_and_edges(mapped) -> None:
    client, base, _ = mapped
    lines = client.get(f"{base}/export/graph.g2o").text.splitlines()
    snapshot = client.get(f"{base}/snapshot").json()
    top = snapshot["particles"][snapshot["top_particle"]]
    vertices = [line.split() for line in lines if line.startswith("VERTEX_SE2")]
    edges = [line.split() for line in lines if line.startswith("EDGE_SE2")]
    assert len(vertices) == NODES and len(edges) == len(top["edges"])
    assert np.allclose([float(v) for v in vertices[-1][2:4]], top["nodes"][-1]["pose"][:2])
    info = [float(v) for v in edges[0][6:]]
    assert len(info) == 6 and info[0] > 0 and info[3] > 0 and info[5] > 0
    newest = [int(edge[2]) for edge in edges]
    assert newest == sorted(newest)  # in order of their newer node


def test_result_json_has_the_replay_keys(mapped) -> None:
    client, base, _ = mapped
    result = client.get(f"{base}/export/result.json").json()
    assert {"tour", "mode", "config", "snapshot", "timing", "metrics"} <= set(result)
    assert result["tour"] == "stata_floor1" and result["mode"] == "semantic"
    assert result["config"]["particles"] == 3 and result["timing"]["nodes"] == NODES
    assert result["metrics"]["ate_rmse_m"] < 2.0  # ground truth of the nodes mapped so far
    baseline = client.get(f"{base}/export/result.json", params={"mode": "baseline"}).json()
    assert baseline["mode"] == "baseline" and baseline["config"]["proposals"]["semantic"] is False


def test_regions_group_connected_nodes_by_label(mapped) -> None:
    client, base, _ = mapped
    regions = client.get(f"{base}/export/regions.json").json()
    lobby = [r for r in regions["regions"] if r["label"] == "elevator lobby"]
    assert lobby and 0 in lobby[0]["nodes"]
    assert lobby[0]["probability"] > 0.5 and len(lobby[0]["centroid_xy"]) == 2
    assert set(regions["vocabulary"]) >= {r["label"] for r in regions["regions"]}


def test_route_from_the_robot_to_a_label(mapped) -> None:
    client, base, _ = mapped
    route = client.get(f"{base}/route", params={"to": "the Elevator Lobby"}).json()
    assert route["label"] == "elevator lobby" and route["from"] == NODES - 1
    assert route["nodes"][0] == NODES - 1 and route["nodes"][-1] == route["to"]
    steps = np.diff(np.array(route["poses"])[:, :2], axis=0)
    assert route["length_m"] == pytest.approx(np.hypot(*steps.T).sum())
    unknown = client.get(f"{base}/route", params={"to": "swimming pool"})
    assert unknown.status_code == 404
    assert "no place called 'swimming pool'" in unknown.json()["detail"]


def test_exports_of_an_empty_map_are_a_conflict(mapped) -> None:
    client, _, _ = mapped
    sid = client.post("/api/sessions", json={"tour": "stata_floor1"}).json()["id"]
    response = client.get(f"/api/sessions/{sid}/export/graph.g2o")
    assert response.status_code == 409 and "no node yet" in response.json()["detail"]
    assert client.get(f"/api/sessions/{sid}/snapshot").json()["node_count"] == 0


def test_result_json_uses_the_truth_the_session_recorded(
    client: TestClient, square_tour: Path, tmp_path: Path
) -> None:
    """The tour file is not read again: its ground truth came in with the messages."""
    uploaded = client.post(
        "/api/sessions/upload", params={"name": "square.jsonl.gz"}, content=square_tour.read_bytes()
    )
    sid = uploaded.json()["id"]
    assert client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": 6}).status_code == 200
    (path,) = (tmp_path / "sessions" / "uploads").iterdir()
    path.unlink()
    result = client.get(f"/api/sessions/{sid}/export/result.json")
    assert result.status_code == 200, result.text
    metrics = result.json()["metrics"]
    assert metrics["ate_rmse_m"] == pytest.approx(0.0, abs=0.05)  # odometry is the truth here

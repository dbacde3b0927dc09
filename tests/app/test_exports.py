"""Exports of a session that round-trip: ROS map pair, g2o, result JSON, regions, routes."""

from __future__ import annotations

import cv2
import gtsam
import numpy as np
import pytest
from fastapi.testclient import TestClient

from app.server.exports import map_yaml, pgm_bytes, read_map, read_pgm
from app.server.factory import create_app
from app.settings import Settings
from core.mapping.occupancy import OccupancyGrid

NODES = 12


@pytest.fixture(scope="module")
def mapped(tmp_path_factory: pytest.TempPathFactory):
    """A client and a stata_floor1 session stepped to NODES nodes."""
    folder = tmp_path_factory.mktemp("exports")
    settings = Settings(particles=3, sessions_dir=folder / "sessions", snapshot_interval_s=0)
    with TestClient(create_app(settings)) as client:
        sid = client.post("/api/sessions", json={"tour": "stata_floor1"}).json()["id"]
        assert (
            client.post(f"/api/sessions/{sid}/replay/step", params={"nodes": NODES}).json()["nodes"]
            == NODES
        )
        yield client, f"/api/sessions/{sid}", folder


def test_grid_round_trips_through_pgm_and_yaml() -> None:
    cells = np.array([[-1, 0, 100], [0, 0, 100]], dtype=np.int8)
    grid = OccupancyGrid(cells, 0.05, (-1.5, 2.25))
    back = read_map(map_yaml(grid), pgm_bytes(grid))
    assert np.array_equal(back.cells, cells)
    assert back.resolution_m == 0.05 and back.origin_xy == (-1.5, 2.25)
    assert read_pgm(pgm_bytes(grid))[0].tolist() == [254, 254, 0]  # top row is the largest y


def test_map_pair_is_readable_by_map_server_conventions(mapped) -> None:
    client, base, folder = mapped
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
    path = folder / "map.pgm"
    path.write_bytes(pgm.content)
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert image.shape == grid.cells.shape and set(np.unique(image)) <= {0, 205, 254}
    finer = read_pgm(client.get(f"{base}/export/map.pgm", params={"resolution_m": 0.05}).content)
    assert finer.shape[0] > grid.cells.shape[0]


def test_g2o_loads_in_gtsam_with_every_node_and_edge(mapped) -> None:
    client, base, folder = mapped
    text = client.get(f"{base}/export/graph.g2o").text
    snapshot = client.get(f"{base}/snapshot").json()
    top = snapshot["particles"][snapshot["top_particle"]]
    path = folder / "graph.g2o"
    path.write_text(text)
    graph, values = gtsam.readG2o(str(path), False)
    assert values.size() == NODES and graph.size() == len(top["edges"])
    pose = values.atPose2(NODES - 1)
    assert np.allclose([pose.x(), pose.y()], top["nodes"][-1]["pose"][:2], atol=1e-6)
    info = [float(v) for v in text.splitlines()[NODES].split()[6:]]
    assert len(info) == 6 and info[0] > 0 and info[3] > 0 and info[5] > 0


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

"""The simulator end to end: message streams, header, determinism, ground truth."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from core.errors import ConfigError
from core.tours.io import TourReader, encode_line, write_tour
from core.tours.recipes import SimulatedRecipe, load_spec
from core.tours.simulation.ground_truth import dead_reckoning_error, simulation_report
from core.tours.simulation.simulator import simulate, simulate_recipe_file


def _lines(recipe_path: Path) -> list[str]:
    header, messages = simulate_recipe_file(recipe_path)
    return [encode_line(header)] + [encode_line(m) for m in messages]


def _with_seed(recipe_path: Path, seed: int) -> Path:
    body = json.loads(recipe_path.read_text())
    body["seed"] = seed
    recipe_path.write_text(json.dumps(body))
    return recipe_path


def test_same_recipe_same_bytes_other_seed_differs(ring_recipe: Path) -> None:
    first, again = _lines(ring_recipe), _lines(ring_recipe)
    assert first == again
    other = _lines(_with_seed(ring_recipe, 4))
    assert other[0] != first[0]  # the header records the seed
    assert sum(a != b for a, b in zip(first[1:], other[1:])) > len(first) // 2


def test_streams_rates_and_time_order(ring_recipe: Path) -> None:
    header, messages = simulate_recipe_file(ring_recipe)
    times = [m.t for m in messages]
    assert times == sorted(times)
    kinds = {
        kind: [m for m in messages if m.type == kind]
        for kind in ("odometry", "scan", "true_pose", "utterance")
    }
    duration = times[-1]
    assert len(kinds["odometry"]) == pytest.approx(duration * 20.0, abs=2)
    assert len(kinds["scan"]) == pytest.approx(duration * 5.0, abs=2)
    assert [m.t for m in kinds["true_pose"]] == [m.t for m in kinds["scan"]]
    assert all(len(s.ranges) == 90 and s.odom is not None for s in kinds["scan"])
    first_odom = kinds["odometry"][0]
    assert (first_odom.x, first_odom.y, first_odom.theta) == (0.0, 0.0, 0.0)
    returns = [r for s in kinds["scan"] for r in s.ranges if r is not None]
    assert 0.0 < min(returns) and max(returns) < 30.0
    assert all(round(r, 3) == r for r in returns)


def test_utterances_come_when_the_waypoint_is_reached(ring_recipe: Path) -> None:
    _, messages = simulate_recipe_file(ring_recipe)
    spoken = [m for m in messages if m.type == "utterance"]
    assert [m.text for m in spoken] == ["this is the lobby", "this is the far corner"]
    assert spoken[0].t == 0.0 and spoken[0].meaning.figure_region == "start"
    truth = [m for m in messages if m.type == "true_pose"]
    near = min(truth, key=lambda m: abs(m.t - spoken[1].t))
    assert math.hypot(near.x - 38.0, near.y - 28.0) < 0.6  # waypoint 2, within a scan step


def test_header_laser_regions_and_provenance(ring_recipe: Path) -> None:
    header, _ = simulate_recipe_file(ring_recipe)
    laser = header.laser
    angles = laser.beam_angles_rad()
    assert angles[0] == pytest.approx(-angles[-1])  # centred sectors: symmetric
    assert laser.angle_increment * laser.beam_count == pytest.approx(math.pi)
    assert laser.range_max == 30.0
    assert [r.id for r in header.regions] == ["start"]
    assert header.provenance.source == "simulated"
    assert header.provenance.source_files == ["world.json", "route.json", "narration.json"]
    assert header.provenance.generator.startswith("semantic-maps ")
    assert header.node_spacing_m == 2.0 and header.license == "CC0-1.0"


def test_written_tour_reads_back_identically(ring_recipe: Path, tmp_path: Path) -> None:
    header, messages = simulate_recipe_file(ring_recipe)
    write_tour(tmp_path / "tour.jsonl.gz", header, messages)
    with TourReader(tmp_path / "tour.jsonl.gz") as reader:
        assert reader.header == header
        assert list(reader) == messages


def test_perfect_odometry_has_no_drift(sim: SimpleNamespace, tmp_path: Path) -> None:
    perfect = {
        "trans_noise_per_sqrt_m": 0.0,
        "rot_noise_per_sqrt_m": 0.0,
        "rot_noise_per_sqrt_rad": 0.0,
        "scale_bias": 0.0,
        "rot_bias_per_m": 0.0,
    }
    recipe = sim.write_recipe(tmp_path, sim.RING_WALLS, sim.RING_LAP, odometry=perfect)
    _, messages = simulate_recipe_file(recipe)
    last_truth = [m.t for m in messages if m.type == "true_pose"][-1]
    drift = dead_reckoning_error(messages, [0.0, 50.0, last_truth])
    assert max(d.position_error_m for d in drift) < 1e-6
    assert max(d.heading_error_deg for d in drift) < 1e-6


def test_default_drift_after_a_lap_is_metres_and_degrees(ring_recipe: Path) -> None:
    _, messages = simulate_recipe_file(ring_recipe)
    report = simulation_report(messages)
    assert 120.0 < report.path_length_m < 126.0
    assert report.scan_count == pytest.approx(report.duration_s * 5.0, abs=2)
    assert report.utterance_count == 2
    assert report.final_drift.position_error_m > 1.0
    assert report.final_drift.heading_error_deg > 5.0


def test_bad_narration_and_walls_are_config_errors(sim: SimpleNamespace, tmp_path: Path) -> None:
    recipe = sim.write_recipe(
        tmp_path, sim.RING_WALLS, sim.RING_LAP, [{"at_waypoint": 9, "text": "nowhere"}]
    )
    with pytest.raises(ConfigError, match=r"narration\.json: entries\.0: waypoint 9 does not"):
        simulate_recipe_file(recipe)
    recipe = sim.write_recipe(tmp_path, sim.RING_WALLS, [(2, 2), (20, 15)])
    with pytest.raises(ConfigError, match=r"route\.json: the route from waypoint 0"):
        simulate(load_spec(recipe, SimulatedRecipe), tmp_path)


def test_grid_world_tour_credits_the_map(sim: SimpleNamespace, tmp_path: Path) -> None:
    cells = np.zeros((60, 40), dtype=np.float32)
    cells[[0, -1], :] = 1.0
    cells[:, [0, -1]] = 1.0
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "box.cmf").write_bytes(sim.cmf_bytes(cells, 0.1))
    sim.write_json(
        tmp_path / "maps" / "world.json", {"kind": "gridmap", "name": "box", "map_file": "box.cmf"}
    )
    recipe = sim.write_recipe(tmp_path, [], [(1, 1), (5, 1), (5, 3)], world="maps/world.json")
    header, messages = simulate_recipe_file(recipe)
    assert "maps/box.cmf" in header.provenance.source_files
    assert "no license" in header.provenance.attribution
    scan = next(m for m in messages if m.type == "scan")
    ahead = scan.ranges_m()[len(scan.ranges) // 2]
    assert ahead == pytest.approx(5.9 - 1.0, abs=0.15)  # east wall cell starts at x = 5.9

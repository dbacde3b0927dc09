"""Replays: the paper's small-tour result on stata_floor1, and a short run of every tour."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest

from core.config import EngineConfig
from core.evaluation.metrics import consistent, false_edge, topology_mass, true_revisits
from core.evaluation.replay import replay
from core.tours.io import TourReader, write_tour
from core.tours.samples import list_sample_tours, resolve_tour


@pytest.fixture(scope="module")
def stata_floor1() -> dict:
    config = EngineConfig(particles=10)
    path = resolve_tour("stata_floor1")
    return {
        "semantic": replay(path, config, name="stata_floor1"),
        "baseline": replay(path, config.for_baseline(), name="stata_floor1"),
    }


def test_language_closes_the_loops_the_baseline_misses(stata_floor1: dict) -> None:
    semantic, baseline = stata_floor1["semantic"].metrics, stata_floor1["baseline"].metrics
    assert semantic["topology_mass"] >= 0.9
    assert baseline["topology_mass"] <= 0.5
    assert baseline["ate_rmse_m"] >= 3 * semantic["ate_rmse_m"]
    assert semantic["ate_rmse_m"] < 1.5
    kinds = {e.kind for e in stata_floor1["semantic"].snapshot.top.edges}
    assert "semantic" in kinds


def test_result_json_has_the_documented_keys(stata_floor1: dict, tmp_path: Path) -> None:
    data = json.loads(json.dumps(stata_floor1["semantic"].to_dict()))
    assert {"tour", "mode", "config", "snapshot", "timing", "metrics"} <= set(data)
    assert set(data["timing"]["node_latency_ms"]) >= {"mean", "p50", "p95", "p99", "max"}
    assert set(data["metrics"]) >= {
        "topology_mass",
        "ate_rmse_m",
        "semantic_accuracy",
        "mean_path_length_m",
        "true_mean_path_length_m",
    }
    assert data["mode"] == "semantic" and data["config"]["particles"] == 10
    assert data["metrics"]["semantic_accuracy"]["gym"] > 0.8


def test_topology_mass_shares_answers_between_particles_and_edges(stata_floor1: dict) -> None:
    """Copies of a particle ask ``consistent`` once and particles with an edge share its
    truth's side: the same mass as asking every particle and edge afresh (semantic and
    baseline runs, so consistent and inconsistent particles both)."""
    for result in stata_floor1.values():
        snapshot, truth, gap = result.snapshot, result.truth, result.config.proposals.min_node_gap
        events = true_revisits(truth.node_xy, truth.matchable, gap)
        afresh = sum(p.weight for p in snapshot.particles if consistent(p, truth, events, gap))
        assert topology_mass(snapshot, truth, gap) == min(float(afresh), 1.0)
        pairs: dict = {}
        for p in snapshot.particles:
            for i, j in ((e.i, e.j) for e in p.edges if e.kind != "temporal"):
                assert false_edge(p, truth, i, j, pairs) == false_edge(p, truth, i, j)
        assert pairs


def prefix(name: str, messages: int, folder: Path) -> Path:
    with TourReader(resolve_tour(name)) as reader:
        path = folder / f"{name}.jsonl"
        write_tour(path, reader.header, itertools.islice(reader, messages))
    return path


@pytest.mark.parametrize("name", list_sample_tours())
def test_short_replay_of_every_sample_tour(name: str, tmp_path: Path) -> None:
    result = replay(prefix(name, 2500, tmp_path), EngineConfig(particles=3), name=name)
    top = result.snapshot.top
    assert len(top.nodes) >= 5
    assert sum(e.kind == "temporal" for e in top.edges) == len(top.nodes) - 1
    assert sum(p.weight for p in result.snapshot.particles) == pytest.approx(1.0)
    if result.truth.has_poses:
        assert 0.0 <= result.metrics["topology_mass"] <= 1.0
        assert result.metrics["ate_rmse_m"] < 5.0
    if result.truth.relations:
        error = result.metrics["relation_error"]
        assert error["relations_used"] > 10 and error["trans_mean_m"] < 0.5
    heard = {
        clause["figure"]
        for event in result.engine.language
        for clause in event.clauses
        if clause["kind"] == "egocentric"
    }
    assert heard <= set(result.snapshot.vocabulary)

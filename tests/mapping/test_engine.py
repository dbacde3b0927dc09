"""The engine on the start of a real sample tour: Algorithm 1's bookkeeping, determinism."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from core.config import EngineConfig
from core.errors import ConfigError
from core.mapping.engine import Engine
from core.tours.io import TourReader
from core.tours.samples import resolve_tour


def run(messages: int, **config) -> Engine:
    with TourReader(resolve_tour("stata_floor1")) as reader:
        engine = Engine(reader.header, EngineConfig(**({"particles": 3} | config)))
        for message in itertools.islice(reader, messages):
            engine.feed(message)
        engine.finish()
    return engine


@pytest.fixture(scope="module")
def engine() -> Engine:
    return run(2000)


def test_nodes_follow_the_spacing(engine: Engine) -> None:
    travelled = engine.nodes[-1].travelled_m
    assert len(engine.nodes) == pytest.approx(travelled / engine.spacing_m, abs=2)
    assert np.all(np.diff([n.travelled_m for n in engine.nodes]) >= engine.spacing_m - 1e-9)


def test_every_particle_has_the_temporal_chain(engine: Engine) -> None:
    snapshot = engine.snapshot()
    assert sum(p.weight for p in snapshot.particles) == pytest.approx(1.0)
    for particle in snapshot.particles:
        temporal = {(e.i, e.j) for e in particle.edges if e.kind == "temporal"}
        assert temporal == {(k, k + 1) for k in range(len(engine.nodes) - 1)}
        assert len(particle.nodes) == len(engine.nodes)


def test_egocentric_words_label_the_node_and_spread_half(engine: Engine) -> None:
    lobby = next(e for e in engine.language if e.text == "This is the elevator lobby")
    assert (lobby.node, lobby.status) == (0, "labelled")
    for particle in engine.snapshot().particles:
        counts = [node.label_counts.get("elevator lobby", 0.0) for node in particle.nodes[:3]]
        assert counts[0] == pytest.approx(1.0) and counts[1] == pytest.approx(0.5)
        assert counts[2] == pytest.approx(0.0)


def test_covariances_are_positive_definite(engine: Engine) -> None:
    for node in engine.snapshot().top.nodes:
        assert np.all(np.linalg.eigvalsh(np.array(node.covariance)) > 0)


def test_same_tour_seed_and_config_give_the_same_snapshot() -> None:
    first, second = run(1200), run(1200)
    assert first.snapshot().to_dict() == second.snapshot().to_dict()


def test_sharing_work_between_copies_changes_nothing() -> None:
    """Copy-on-write pose graphs after resampling: the same map as deep copies, with fewer
    graphs to update while copies agree, and a graph never held by two once they differ."""
    snapshots, fewest = [], []
    for share in (True, False):
        with TourReader(resolve_tour("stata_floor1")) as reader:
            engine = Engine(reader.header, EngineConfig(particles=6, share_particle_work=share))
            graphs = []
            for message in reader:  # the first resampling comes late in the tour
                if engine.feed(message):
                    holders = [id(p.pose_graph) for p in engine.particles]
                    graphs.append(len(set(holders)))
                    for p in engine.particles:
                        assert p.graph_shared == (holders.count(id(p.pose_graph)) > 1)
        snapshots.append(engine.snapshot().to_dict())
        fewest.append(min(graphs[1:]))
    assert snapshots[0] == snapshots[1]
    assert fewest[0] < 6 and fewest[1] == 6


def test_baseline_never_adds_semantic_edges() -> None:
    engine = run(2000, proposals={"semantic": False})
    assert engine.config.mode == "baseline"
    assert all(e.kind != "semantic" for p in engine.snapshot().particles for e in p.edges)


def test_mode_is_derived_from_the_semantic_proposals_switch() -> None:
    semantic = EngineConfig(particles=3)
    baseline = semantic.for_baseline()
    assert (semantic.mode, baseline.mode) == ("semantic", "baseline")
    assert baseline.proposals.semantic is False and baseline.particles == 3
    recorded = baseline.model_dump()
    assert recorded["mode"] == "baseline" and recorded["proposals"]["semantic"] is False
    assert list(recorded)[:2] == ["mode", "particles"]
    assert EngineConfig.model_validate(recorded) == baseline  # a recorded config reads back
    with pytest.raises(ConfigError, match="mode 'baseline' disagrees"):
        EngineConfig(mode="baseline")  # one switch: proposals.semantic


def test_the_matcher_takes_the_configs_matcher_section(engine: Engine) -> None:
    assert engine.matcher.config is engine.config.matcher
    assert engine.verifier.coarse.config.resolution_m == engine.config.matcher.coarse_resolution_m
    assert engine.verifier.coarse.config.max_query_points == 300

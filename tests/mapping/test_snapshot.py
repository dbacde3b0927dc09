"""Snapshots: copies of a particle share their frozen nodes, and ``to_dict`` is exactly
``dataclasses.asdict`` with every dict the caller's own."""

from __future__ import annotations

import dataclasses
import itertools

import pytest

from core.config import EngineConfig
from core.mapping.engine import Engine
from core.mapping.snapshot import Snapshot, take_snapshot
from core.tours.io import TourReader
from core.tours.samples import resolve_tour


@pytest.fixture(scope="module")
def engine() -> Engine:
    """stata_floor1's start: labels heard, a few loop closures, 4 particles."""
    with TourReader(resolve_tour("stata_floor1")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=4))
        for message in itertools.islice(reader, 2500):
            engine.feed(message)
    return engine


def _snapshot(engine: Engine, particles: list) -> Snapshot:
    times = [node.t for node in engine.nodes]
    return take_snapshot(particles, times, engine.vocabulary.labels)


def test_particles_share_nodes_exactly_when_graph_object_and_counts_agree(
    engine: Engine,
) -> None:
    first = engine.particles[0]
    particles = [*engine.particles, first.copy(True), first.copy(False)]  # shared, deep
    shots = _snapshot(engine, particles).particles
    size = len(engine.vocabulary)
    for (a, shot_a), (b, shot_b) in itertools.combinations(zip(particles, shots), 2):
        agree = (
            a.pose_graph is b.pose_graph
            and (a.labels.evidence(size) == b.labels.evidence(size)).all()
        )
        assert (shot_a.nodes is shot_b.nodes) == agree
    assert shots[-2].nodes is shots[0].nodes
    assert shots[-1].nodes is not shots[0].nodes and shots[-1].nodes == shots[0].nodes
    for particle, shot in zip(particles, shots):  # each as a snapshot of it alone gives
        assert _snapshot(engine, [particle]).particles[0].nodes == shot.nodes


def test_a_copy_whose_labels_differ_gets_its_own_nodes(engine: Engine) -> None:
    first = engine.particles[0]
    twin = first.copy(True)
    twin.labels.observe(1, 0, 1.0)  # same graph, one more word at node 1
    shots = _snapshot(engine, [first, twin]).particles
    assert shots[1].nodes is not shots[0].nodes
    assert shots[1].nodes[1].label_counts != shots[0].nodes[1].label_counts
    assert shots[1].nodes[2] == shots[0].nodes[2]


def test_to_dict_is_asdict_and_the_callers_own(engine: Engine) -> None:
    particles = [engine.particles[0], engine.particles[0].copy(True), *engine.particles[1:]]
    snapshot = _snapshot(engine, particles)
    data = snapshot.to_dict()
    assert data == dataclasses.asdict(snapshot)
    assert list(data) == list(dataclasses.asdict(snapshot))  # the same key order
    node = data["particles"][0]["nodes"][1]
    label = next(iter(node["labels"]))
    node["labels"][label] = -1.0  # a caller's edit stays in its copy
    assert data["particles"][1]["nodes"][1]["labels"][label] != -1.0
    assert snapshot.particles[0].nodes[1].labels[label] != -1.0

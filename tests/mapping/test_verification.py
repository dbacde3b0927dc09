"""Verifying all particles' candidates together: lattice regions, hull searches, the budget."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from core.config import EngineConfig, MatcherSettings
from core.mapping.engine import Engine
from core.mapping.loop_closure import LoopClosureVerifier
from core.mapping.nodes import Node
from core.mapping.pose_graph import Constraint, PoseGraph
from core.mapping.proposals import Candidate
from core.mapping.scan_matching import ScanMatcher, exhaustive_match
from core.mapping.search_lattice import Box, Lattice
from core.mapping.verification import _search_group, search_box, verify_all
from core.se2 import between
from core.tours.io import TourReader
from core.tours.samples import resolve_tour


def verifier() -> LoopClosureVerifier:
    settings = MatcherSettings()
    return LoopClosureVerifier(ScanMatcher(settings), settings, gate=16.27)


def chained(nodes: list[Node], offset: np.ndarray, sigma_m: float) -> PoseGraph:
    """A graph of the front end's steps, the first step off by ``offset``."""
    graph = PoseGraph(nodes[0].T_odom_node)
    for previous, node in zip(nodes, nodes[1:]):
        step = between(previous.T_odom_node, node.T_odom_node)
        step = step + offset if previous.id == 0 else step
        graph.add_node(Constraint(previous.id, node.id, step, np.diag([sigma_m**2] * 2 + [1e-3])))
    return graph


def test_a_box_holds_the_lattice_poses_of_its_region_and_the_matcher_searches_them(
    aces_nodes: list[Node],
) -> None:
    settings = MatcherSettings()
    old, new = aces_nodes[0].local_map, aces_nodes[4].local_map
    lattice = Lattice.of(settings, new, 0.3)
    box = lattice.box(np.array([0.83, -0.41, 2.2]), (0.31, 0.22, 0.05))
    assert (box.x0 * 0.05, box.x1 * 0.05) == pytest.approx((0.55, 1.15))  # 0.52-1.14, odd count
    assert (box.x1 - box.x0) % 2 == (box.y1 - box.y0) % 2 == (box.a1 - box.a0) % 2 == 0
    prior, window = box.window(lattice)
    found = exhaustive_match(old, new, prior, window, settings)
    cells = found.pose[:2] / settings.resolution_m
    np.testing.assert_allclose(cells, np.round(cells), atol=1e-6)  # on the lattice
    assert box.contains(found.pose, lattice)
    headings = found.pose[2] / lattice.step_rad
    assert headings == pytest.approx(round(headings), abs=1e-6)


def test_the_hull_answers_every_region_holding_its_best_as_its_own_search_would(
    aces_nodes: list[Node],
) -> None:
    """Particles' priors for one pair up to a metre apart: one search over their hull, and
    each region gets the very result its own search gives."""
    nodes, v = aces_nodes[:5], verifier()
    candidate = Candidate(new=4, old=0, kind="metric", probability=1.0)
    offsets = ([0.0, 0.0, 0.0], [0.4, -0.3, 0.02], [-0.6, 0.5, -0.03])
    requests = [v.request(candidate, chained(nodes, np.array(o), 0.3), nodes) for o in offsets]
    maps = v.submaps(nodes, 0, 4)
    lattice = Lattice.of(v.coarse.config, maps[1], float(offsets[0][2]))
    boxes = [lattice.box(r.centre, r.half) for r in requests if r is not None]
    assert len(set(boxes)) == 3
    together = _search_group(v, (0, 4), maps, lattice, boxes, True)
    assert v.matches_run == 1  # the hull alone
    seed = search_box(v, (0, 4), maps, lattice, Box.hull(boxes), True).seed
    assert all(box.contains(seed, lattice) for box in boxes)
    # a region beside the first that just misses the hull's best gets its own search
    col = lattice.indices(seed)[0]
    beside = dataclasses.replace(boxes[0], x0=col + 1, x1=col + 1 + boxes[0].x1 - boxes[0].x0)
    together += _search_group(v, (0, 4), maps, lattice, [boxes[0], beside], True)[1:]
    assert v.matches_run <= 3 and not beside.contains(seed, lattice)
    for box, result in zip([*boxes, beside], together):
        own = search_box(verifier(), (0, 4), maps, lattice, box, True).result
        np.testing.assert_allclose(result.pose, own.pose, atol=1e-9)
        assert result.score == pytest.approx(own.score, abs=1e-12)
    assert together[0].score >= MatcherSettings().min_score  # a real match, not a shared miss


def test_the_budget_searches_the_likeliest_pairs_and_defers_the_rest_once(
    aces_nodes: list[Node],
) -> None:
    nodes, v = aces_nodes[:5], verifier()
    graph = chained(nodes, np.zeros(3), 0.3)
    asked = [Candidate(new=4, old=k, kind="metric", probability=p) for k, p in ((0, 0.2), (1, 0.5))]
    verdicts = verify_all(v, [(graph, asked)], nodes, budget=1)
    assert v.matches_run == 1 and verdicts.deferred == [[asked[0]]]  # the likelier first
    fresh = Candidate(new=4, old=2, kind="metric", probability=0.9)
    later = verify_all(v, [(graph, [fresh, asked[0]])], nodes, budget=1, waited={asked[0]})
    assert v.matches_run == 2 and later.deferred == [[fresh]]  # what waited goes first
    unbounded = verify_all(verifier(), [(graph, [*asked, fresh])], nodes)
    assert unbounded.deferred == [[]]


class Watched:
    """A generator that refuses draws while ``verifying[0]``."""

    def __init__(self, draws: np.random.Generator, verifying: list[bool]) -> None:
        self.draws, self.verifying = draws, verifying

    def __getattr__(self, name: str):
        assert not self.verifying[0], f"verification drew rng.{name}"
        return getattr(self.draws, name)


def test_verifying_draws_no_random_numbers_and_a_slack_budget_changes_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Candidates are gathered from every particle before any is verified: the filter's
    draws are those of the particle-by-particle order only if verification draws none."""
    import core.mapping.engine as engine_module

    verifying = [False]

    def guarded(*args, **kwargs):
        verifying[0] = True
        try:
            return verify_all(*args, **kwargs)
        finally:
            verifying[0] = False

    monkeypatch.setattr(engine_module, "verify_all", guarded)
    snapshots = []
    for budget in (None, 1000):
        with TourReader(resolve_tour("stata_floor1")) as reader:
            engine = Engine(reader.header, EngineConfig(particles=4))
            engine.verifier.searches_per_node = budget
            engine.rng = Watched(engine.rng, verifying)  # type: ignore[assignment]
            for message in itertools.islice(reader, 2500):
                engine.feed(message)
        snapshots.append(engine.snapshot().to_dict())
        assert engine.verifier.matches_run > 0
    assert snapshots[0] == snapshots[1]


def test_deferred_candidates_are_verified_at_the_next_node_in_their_own_particle() -> None:
    with TourReader(resolve_tour("stata_floor1")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=4))
        engine.verifier.searches_per_node = 1
        waited = 0
        for message in itertools.islice(reader, 4000):
            for node in engine.feed(message):
                assert len(engine._deferred) == len(engine.particles)
                for particle, late in zip(engine.particles, engine._deferred):
                    assert all(
                        c.new == node.id and not particle.has_edge(c.old, c.new) for c in late
                    )
                waited += sum(map(len, engine._deferred))
    assert waited > 0
    assert math.isfinite(engine.snapshot().particles[0].weight)

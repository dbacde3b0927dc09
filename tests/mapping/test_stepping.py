"""One engine step over all particles: candidates gathered before any is verified, and the
priors' groups drawn from all of them, the same for every graph."""

from __future__ import annotations

import itertools
from dataclasses import fields

import numpy as np
import pytest

import core.mapping.engine as engine_module
from core.config import EngineConfig
from core.mapping.engine import Engine
from core.mapping.loop_closure import log_likelihood
from core.mapping.proposals import Candidate
from core.mapping.random_streams import RandomStreams
from core.mapping.stepping import one_per_pair, prior_groups
from core.tours.io import TourReader
from core.tours.samples import resolve_tour


def test_groups_hold_each_pair_once_by_new_node_in_runs_of_older_nodes() -> None:
    pairs = [(40, 5), (40, 30), (40, 12), (40, 5), (40, 21), (33, 2), (40, 9)]
    candidates = [Candidate(new, old, "metric", 0.5) for new, old in pairs]
    assert prior_groups(candidates, 2) == [
        [(2, 33)],
        [(5, 40), (9, 40)],
        [(12, 40), (21, 40)],
        [(30, 40)],
    ]
    assert prior_groups(reversed(candidates), 16) == [
        [(2, 33)],
        [(5, 40), (9, 40), (12, 40), (21, 40), (30, 40)],
    ]
    assert prior_groups([], 16) == []


def test_a_pair_drawn_by_distance_and_by_label_is_one_candidate_the_first_kept() -> None:
    drawn = [
        Candidate(40, 5, "metric", 0.3),
        Candidate(40, 12, "metric", 0.2),
        Candidate(40, 5, "semantic", 0.9),  # the same scan match: one measurement
        Candidate(33, 5, "semantic", 0.8),  # another pair
        Candidate(40, 12, "semantic", 0.7),
    ]
    assert one_per_pair(drawn) == [drawn[0], drawn[1], drawn[3]]
    assert one_per_pair([]) == []


class Watched:
    """A generator that refuses draws while ``verifying[0]``."""

    def __init__(self, draws: np.random.Generator, verifying: list[bool]) -> None:
        self.draws, self.verifying = draws, verifying

    def __getattr__(self, name: str):
        assert not self.verifying[0], f"verification drew rng.{name}"
        return getattr(self.draws, name)


def test_verification_draws_no_random_numbers_and_graphs_in_one_state_plan_as_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The filter's draws are those of the particle-by-particle order only if verifying,
    now after every particle has drawn its candidates, draws none. Graphs in one state
    share one plan, which holds every pair their particles verify."""
    verifying, steps = [False], []
    verified_of = Engine._verified_of

    def guarded(self: Engine, particle, candidates):
        if particle is self.particles[0]:
            steps.append([(p.pose_graph.state_key, p.pose_graph._planned) for p in self.particles])
        plan = particle.pose_graph._planned
        assert all((c.old, c.new) in plan for c in candidates)
        verifying[0] = True
        try:
            return verified_of(self, particle, candidates)
        finally:
            verifying[0] = False

    monkeypatch.setattr(Engine, "_verified_of", guarded)
    with TourReader(resolve_tour("stata_floor1")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=4))
        s = engine.random
        engine.random = RandomStreams(  # type: ignore[arg-type]
            **{f.name: Watched(getattr(s, f.name), verifying) for f in fields(s)}
        )
        for message in itertools.islice(reader, 2500):
            engine.feed(message)
    assert engine.verifier.matches_run > 0
    for step in steps:
        plans = {key: id(plan) for key, plan in step}
        assert len(plans) == len({id(plan) for _, plan in step})  # one plan per state
    assert any(len({key for key, _ in step}) < len(step) for step in steps)
    assert any(plan for step in steps for _, plan in step)


def test_the_weights_ask_only_planned_priors(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every measurement of z_t is weighted in every state with a prior of a planned group
    (``plan_weights``): its own candidates' groups, or one more per new node."""
    asked: list[bool] = []

    def checked(graph, measurement):
        asked.append(graph.planned(measurement.candidate.old, measurement.candidate.new))
        return log_likelihood(graph, measurement)

    monkeypatch.setattr(engine_module, "log_likelihood", checked)
    with TourReader(resolve_tour("offices")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=4))
        for message in itertools.islice(reader, 2000):
            engine.feed(message)
    assert len(asked) > 4 and all(asked)

"""A retry that stops early (``settle_bound``, the rules before it) is the full answer."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import core.mapping.settle_bound as settle_bound
from core.language.grounding import load_default
from core.language.grounding_graph import GroundingGraph, within
from core.mapping.allocentric import AllocentricGrounder, QueuedDescription, _Fit
from core.mapping.figure_places import NAMED_PLACE_M, fold_copies, via_frontier, with_frontier
from core.mapping.labels import Vocabulary
from core.mapping.particles import Particle
from tests.mapping.test_allocentric_retry import tour


class Checked(AllocentricGrounder):
    """The grounder, checking every early answer against scoring in full."""

    stopped = 0
    bounded = 0

    def _ground(
        self,
        particle: Particle,
        description: QueuedDescription,
        evidence: np.ndarray,
        settling: int | None = None,
    ) -> _Fit | None:
        fit = super()._ground(particle, description, evidence, settling)
        if fit is None and settling is not None:
            full = super()._ground(particle, description, evidence)
            assert full is None or not self._settled(full, description, settling)
            Checked.stopped += 1
        return fit


def test_every_early_stop_is_a_retry_that_would_not_settle(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    bound = settle_bound.surely_unsettled

    def counted(*args, **kwargs):  # type: ignore[no-untyped-def]
        unsettled = bound(*args, **kwargs)
        Checked.bounded += unsettled
        return unsettled

    monkeypatch.setattr("core.mapping.allocentric.surely_unsettled", counted)
    vocabulary = Vocabulary()
    _, applied = tour(Checked(load_default(), vocabulary), vocabulary)
    assert applied  # descriptions still ground (the same ones: test_allocentric_retry)
    assert Checked.stopped > Checked.bounded > 0  # the bound stopped some, not all


@pytest.mark.parametrize("unreached", [(), (3,), (2, 9)])
def test_the_few_nodes_scores_are_the_full_scorings_to_rounding(unreached) -> None:  # type: ignore[no-untyped-def]
    """``_likelihoods`` of some nodes = ``figure_likelihoods`` folded (``fold_copies``), to
    1e-12, on a corridor with a room off it, copies joined to the frontier included."""
    model = load_default()
    steps = [(2.0, 0.0)] * 6 + [(0.0, 2.0)] * 3 + [(2.0, 0.0)] * 4
    xy = np.cumsum([(0.0, 0.0), *steps], axis=0) + 0.01 * np.sin(np.arange(len(steps) + 1))[:, None]
    poses = np.column_stack([xy, np.zeros(len(xy))])
    edges = tuple((k, k + 1) for k in range(len(xy) - 1)) + ((1, 8),)
    poses, edges = with_frontier(poses, edges)
    mask = np.zeros(len(poses), dtype=bool)
    mask[list(unreached)] = True
    graph, copies = via_frontier(GroundingGraph(poses[:, :2], edges, poses[:, 2]), mask)
    p_landmark = np.zeros(graph.n_nodes)
    p_landmark[[2, 3, 4, 10]] = [0.5, 0.2, 0.2, 0.1]
    nodes = np.array([0, 3, 5, 7, 9, 11, len(poses) - 1])
    for said in (4, 6, 10):
        for relation in ("down", "past", "near", "at the end of"):
            scores = settle_bound._likelihoods(
                model, relation, graph, (said, 0.3), p_landmark, copies, nodes
            )
            full = model.figure_likelihoods(relation, graph, said, 0.3, p_landmark)
            assert scores is not None
            np.testing.assert_allclose(scores, fold_copies(full, copies)[nodes], rtol=0, atol=1e-12)


WARM_SCRIPT = """
import itertools, json
import core.mapping.allocentric as allocentric
from core.config import EngineConfig
from core.language.column_kernels import column_likelihoods
from core.mapping.engine import Engine
from core.tours.io import TourReader
from core.tours.samples import resolve_tour
bound, stops = allocentric.surely_unsettled, []
def counted(*args):
    stops.append(bound(*args))
    return stops[-1]
allocentric.surely_unsettled = counted
signatures = lambda: sorted(map(str, column_likelihoods.signatures))
with TourReader(resolve_tour("offices")) as reader:
    engine = Engine(reader.header, EngineConfig(particles=3))  # its grounder warms the bound
    warmed = signatures()
    for message in itertools.islice(reader, 6000):
        engine.feed(message)
print(json.dumps({"warmed": warmed, "after": signatures(), "stopped": sum(stops)}))
"""


def test_a_fresh_process_has_the_bound_compiled_before_the_first_node() -> None:
    out = subprocess.run(
        [sys.executable, "-c", WARM_SCRIPT], capture_output=True, text=True, check=True, timeout=900
    )
    run = json.loads(out.stdout.strip().splitlines()[-1])
    assert run["stopped"] > 0  # the bound decided retries of a real tour
    assert run["warmed"] and run["after"] == run["warmed"]  # and compiled nothing then


def test_early_stops_where_the_figure_was_named_are_retries_that_would_not_settle(
    monkeypatch,  # type: ignore[no-untyped-def]
) -> None:
    """The named-instance rule (``_surely_kept``) lets the bound stop retries of a description
    whose figure some node heard; each stop is checked against scoring in full (``Checked``)."""
    bound, named_stops = settle_bound.surely_unsettled, []

    def counted(*args, **kwargs):  # type: ignore[no-untyped-def]
        unsettled = bound(*args, **kwargs)
        settling = args[-1]
        named_stops.append(unsettled and bool(settling.named.any()))
        return unsettled

    monkeypatch.setattr("core.mapping.allocentric.surely_unsettled", counted)
    vocabulary = Vocabulary()
    _, applied = tour(Checked(load_default(), vocabulary), vocabulary)
    assert applied and any(named_stops)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 14))
def test_a_node_surely_kept_is_kept_whichever_scores_lie_within_the_bounds(
    seed: int, count: int
) -> None:
    """``_surely_kept``: for scores drawn between the bounds, the grounder's rule (the best
    node's instance: named nodes within ``NAMED_PLACE_M`` of it; kept: nodes within that of
    one) keeps every node said to be surely kept."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 8.0, size=(count + 1, 2))  # the last one the frontier
    named = np.append(rng.random(count) < 0.3, False)
    nodes = np.flatnonzero(rng.random(count + 1) < 0.7)
    mapped = nodes < count
    lower = rng.random(len(nodes)) * (rng.random(len(nodes)) < 0.8)
    upper = lower + rng.random(len(nodes)) * 0.3
    kept = settle_bound._surely_kept(xy, named, nodes, (lower, upper), mapped)
    for _ in range(20):
        scores = np.zeros(count + 1)
        scores[nodes] = lower + rng.random(len(nodes)) * (upper - lower)
        best = np.zeros(count + 1, dtype=bool)
        best[np.argmax(scores[:count])] = True
        instance = named & within(xy, best, NAMED_PLACE_M)
        rule = within(xy, instance, NAMED_PLACE_M) if instance.any() else np.ones(count + 1, bool)
        assert not np.any(kept & ~rule[nodes])

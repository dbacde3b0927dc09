"""A retry scores only what could settle, and grounds exactly what scoring everything did."""

from __future__ import annotations

import numpy as np

from core.language.grounding import GroundingModel, load_default
from core.mapping.allocentric import AllocentricGrounder, QueuedDescription, _Fit
from core.mapping.labels import Vocabulary
from core.mapping.particles import Particle
from tests.mapping.test_allocentric import (
    AROUND,
    RIGHT,
    STEP,
    TURN,
    corridor_particle,
    describe,
    named_walk,
)


class ScoresEverything(AllocentricGrounder):
    """The grounder as it was: every retry scores every queued description in full."""

    def _fit(
        self, particle: Particle, description: QueuedDescription, settling: int | None = None
    ) -> _Fit | None:
        return super()._fit(particle, description)


class Counting:
    """The grounding model, counting its calls (one per scored description)."""

    def __init__(self, model: GroundingModel) -> None:
        self.model, self.calls = model, 0

    def figure_likelihoods(self, *args, **kwargs) -> np.ndarray:  # type: ignore[no-untyped-def]
        self.calls += 1
        return self.model.figure_likelihoods(*args, **kwargs)

    def form(self, relation: str) -> tuple[np.ndarray, np.ndarray]:
        """The relation's weights (``settle_bound`` scores a few nodes with them: not counted)."""
        return self.model.form(relation)


def tour(grounder: AllocentricGrounder, vocabulary: Vocabulary) -> tuple[Particle, list]:
    """A corridor (hallway named at 1), a room off it (Carrie's office, named at 8) where
    four descriptions are said, then back out, on down the corridor and 60 m beyond."""
    particle = corridor_particle(6)
    particle.labels.observe(1, vocabulary.index("hallway"), 1.0)
    applied = named_walk(grounder, particle, vocabulary, [TURN, STEP, STEP], {8: "carrie's office"})
    for text in (
        "The conference room is next to Carrie's office",
        "The lab is down the hallway",
        "The lobby is at the end of the hallway",
        "The kitchen is near the hallway",
    ):
        particle.queue.append(describe(text, node=8))
    steps = [AROUND, STEP, STEP, RIGHT] + [STEP] * 8 + [TURN] + [STEP] * 36
    applied += named_walk(grounder, particle, vocabulary, steps, {16: "kitchen", 24: "lab"})
    return particle, applied


def test_a_retry_scores_only_what_could_settle_and_grounds_the_same() -> None:
    results, calls = [], []  # type: ignore[var-annotated]
    for kind in (AllocentricGrounder, ScoresEverything):
        vocabulary = Vocabulary()
        model = Counting(load_default())
        calls.append(model)
        grounder = kind(model, vocabulary)  # type: ignore[arg-type]
        results.append((vocabulary, *tour(grounder, vocabulary)))
    (vocabulary, particle, applied), (reference_vocabulary, reference, expected) = results
    assert applied and len(applied) == len(expected)  # something grounded, the same things
    for grounding, same in zip(applied, expected):
        assert grounding.description == same.description
        assert grounding.applied_at_node == same.applied_at_node
        np.testing.assert_array_equal(grounding.figure_likelihoods, same.figure_likelihoods)
        np.testing.assert_array_equal(grounding.place_posterior, same.place_posterior)
    assert particle.queue == reference.queue
    assert vocabulary.labels == reference_vocabulary.labels
    np.testing.assert_array_equal(
        particle.labels.evidence(len(vocabulary)),
        reference.labels.evidence(len(vocabulary)),
    )
    assert 0 < calls[0].calls < calls[1].calls  # retries that could not settle: not scored

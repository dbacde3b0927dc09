"""Undoing an utterance on a real sample tour: the labels end as if it was never said.

The runs are labels-only (``EngineConfig.for_labels_only``): language then never changes
which edges are proposed, so a run with the utterance undone and a run without it share
their topology and poses, and their labels can be compared node for node."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from core.config import EngineConfig
from core.mapping.engine import Engine
from core.tours.format import UtteranceMessage
from core.tours.io import TourReader
from core.tours.samples import resolve_tour

MESSAGES = 2600


def run(extra: dict[int, UtteranceMessage], until: int = MESSAGES) -> Engine:
    """The sample tour's first ``until`` messages, with ``extra[k]`` fed before message k."""
    config = EngineConfig(particles=3).for_labels_only()
    with TourReader(resolve_tour("stata_floor1")) as reader:
        engine = Engine(reader.header, config)
        for k, message in enumerate(itertools.islice(reader, until)):
            if k in extra:
                engine.feed(extra[k])
            engine.feed(message)
    return engine


def labels_by_name(engine: Engine) -> list[dict[str, np.ndarray]]:
    """Per particle, every label's counts over the nodes (labels heard in neither run: 0)."""
    vocabulary = engine.vocabulary.labels
    return [
        {name: particle.labels.evidence(len(vocabulary))[:, k] for k, name in enumerate(vocabulary)}
        for particle in engine.particles
    ]


def assert_same_labels(undone: Engine, never: Engine) -> None:
    assert len(undone.nodes) == len(never.nodes)
    for mine, theirs in zip(labels_by_name(undone), labels_by_name(never)):
        for name in mine.keys() | theirs.keys():
            zero = np.zeros(len(undone.nodes))
            np.testing.assert_allclose(mine.get(name, zero), theirs.get(name, zero), atol=1e-12)


@pytest.fixture(scope="module")
def never_said() -> Engine:
    return run({})


def test_an_egocentric_label_and_what_it_propagated_are_taken_back(never_said: Engine) -> None:
    kitchen = UtteranceMessage(t=20.0, text="This is the kitchen")
    engine = run({600: kitchen})
    node = next(n.id for n in engine.nodes if kitchen in n.utterances)
    kitchen_counts = labels_by_name(engine)[0]["kitchen"]
    assert kitchen_counts[node] == 1.0 and kitchen_counts[node + 1] == 0.5  # said, and spread
    retraction = engine.retract_utterance(kitchen)
    assert retraction is not None
    assert (retraction.node, retraction.labels) == (node, ("kitchen",))
    assert all(kitchen not in n.utterances for n in engine.nodes)
    assert_same_labels(engine, never_said)
    for particle in engine.particles:
        assert (
            particle.labels.informative()[node]
            == never_said.particles[0].labels.informative()[node]
        )
    assert engine.retract_utterance(kitchen) is None  # once undone, it is gone


def test_a_description_is_dequeued_or_its_grounding_subtracted(never_said: Engine) -> None:
    lab = UtteranceMessage(t=36.0, text="The lab is down the hallway")
    engine = run({1080: lab})
    states = [
        (
            lab.text in [d.text for d in p.queue],
            any(g.description.text == lab.text for g in p.groundings),
        )
        for p in engine.particles
    ]
    assert all(queued != grounded for queued, grounded in states)  # each particle holds it once
    retraction = engine.retract_utterance(lab)
    assert retraction is not None and retraction.labels == ()
    assert retraction.queued + retraction.grounded == len(engine.particles)
    assert retraction.grounded > 0  # this tour grounds it (seed 0): the Δα is subtracted
    assert all(not p.queue and not p.groundings for p in engine.particles)
    assert_same_labels(engine, never_said)


def test_words_of_the_node_still_open_are_dropped_before_they_are_heard() -> None:
    gym = UtteranceMessage(t=20.0, text="This is the gym")
    with TourReader(resolve_tour("stata_floor1")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=2).for_labels_only())
        for message in itertools.islice(reader, 600):
            engine.feed(message)
        engine.feed(gym)
        retraction = engine.retract_utterance(gym)
        assert retraction is not None and retraction.node is None
        for message in itertools.islice(reader, 400):
            engine.feed(message)
    assert all(gym not in n.utterances for n in engine.nodes)
    assert "gym" not in engine.vocabulary.labels

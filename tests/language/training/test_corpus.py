"""The grounding corpus: seeded, balanced examples, and the trained model's edge."""

from __future__ import annotations

import numpy as np
import pytest

from core.language.grounding import RELATIONS, evaluate, load_default
from core.language.training.corpus import build_corpus
from core.language.training.fitting import evaluate_distance_rule


@pytest.fixture(scope="module")
def offices_corpus():
    """The held-out world only (the shipped model never saw it)."""
    return build_corpus(seed=1, only={"offices"})


def test_corpus_is_seeded_balanced_and_covers_every_relation(offices_corpus) -> None:
    again = build_corpus(seed=1, only={"offices"})
    examples = offices_corpus.held_out
    assert len(offices_corpus.train) == 0 and len(examples) > 2000
    np.testing.assert_array_equal(again.held_out.features, examples.features)
    np.testing.assert_array_equal(again.held_out.label, examples.label)
    for relation in RELATIONS:
        labels = examples.label[examples.relation == relation]
        assert len(labels) >= 50 and np.mean(labels) == pytest.approx(0.5, abs=0.02)
    assert 10 <= examples.human.sum() and np.all(np.isfinite(examples.features))


def test_trained_model_beats_the_distance_only_rule_on_the_held_out_world(offices_corpus):
    model = load_default()
    radii = model.provenance["distance_rule_radius_m"]
    examples = offices_corpus.held_out
    ours, rule = evaluate(model, examples), evaluate_distance_rule(radii, examples)
    assert ours["all"] > 0.85 and ours["all"] > rule["all"] + 0.08
    for relation in ("down", "through", "across", "past", "beyond", "away from"):
        assert ours[relation] > rule[relation], relation
    human = examples.where(examples.human)
    assert evaluate(model, human)["all"] > evaluate_distance_rule(radii, human)["all"]

"""The grounding corpus: seeded, balanced examples, and the trained model's edge."""

from __future__ import annotations

import numpy as np
import pytest

from core.language.grounding import RELATIONS, evaluate, load_default
from core.language.training.corpus import PAIRS_PER_GROUP, _negatives, build_corpus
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


def test_relations_past_the_landmark_learn_from_its_own_far_nodes() -> None:
    # ten negatives: nodes 0-5 in the landmark region (the hallway), 6-9 outside it
    labels = np.zeros(10, dtype=int)
    in_l = np.arange(10) < 6
    robot_dist_m = np.array([0.0, 2, 4, 6, 30, 32, 8, 9, 10, 11])
    far_end = []
    for seed in range(50):
        rng = np.random.default_rng(seed)
        near = _negatives(labels, in_l, rng, "near", robot_dist_m)
        assert np.count_nonzero(in_l[near]) == 2 and set(range(6, 10)) <= set(near)
        end = _negatives(labels, in_l, rng, "at the end of", robot_dist_m)
        assert np.count_nonzero(in_l[end]) == PAIRS_PER_GROUP and set(range(6, 10)) <= set(end)
        far_end.append(np.isin([4, 5], end).sum())
    assert np.mean(far_end) > 1.5  # the hallway's far part, where "the end" is confused

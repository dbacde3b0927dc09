"""Training the G³ grounding model (``semantic-maps train-grounding``) and the
distance-only rule it is compared with.

The corpus comes from ``core.language.training.corpus`` (held-out world: ``offices``); the model
is fitted by maximum likelihood per relation (``core.language.grounding.train``) and carries its
provenance and held-out accuracy into the versioned weights file it is saved to.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from core.language.grounding import RELATIONS, GroundingModel, evaluate, train
from core.language.training.corpus import Corpus, Examples


def fit_distance_rule(examples: Examples) -> dict[str, float]:
    """Distance-only baseline: per relation the radius τ (m) for which "figure within τ of
    the landmark" best matches the training labels."""
    radii = {}
    for relation in RELATIONS:
        mask = examples.relation == relation
        d, y = examples.figure_landmark_m[mask], examples.label[mask]
        candidates = np.concatenate([[0.0], np.unique(d)])
        accuracy = [np.mean((d <= t) == y) for t in candidates]
        radii[relation] = float(candidates[int(np.argmax(accuracy))]) if len(d) else 0.0
    return radii


def evaluate_distance_rule(radii: dict[str, float], examples: Examples) -> dict[str, float]:
    """Accuracy per relation (and "all") of the distance-only rule."""
    correct = (
        examples.figure_landmark_m <= np.array([radii.get(r, 0.0) for r in examples.relation])
    ) == examples.label
    scores = {
        r: float(np.mean(correct[examples.relation == r]))
        for r in RELATIONS
        if np.any(examples.relation == r)
    }
    scores["all"] = float(np.mean(correct))
    return scores


@dataclass(frozen=True)
class GroundingFit:
    """A trained model (provenance filled in) and its held-out accuracy next to the rule's.

    Accuracies map each relation present in the held-out world, and "all", to a share;
    ``held_out_counts`` the same keys to example counts. ``human_accuracy`` holds the
    model's and the rule's accuracy on the held-out guide narration (None without any).
    """

    model: GroundingModel
    seed: int
    train_examples: int
    held_out_examples: int
    held_out_world: str
    held_out_counts: dict[str, int]
    model_accuracy: dict[str, float]
    distance_only_accuracy: dict[str, float]
    human_accuracy: dict[str, float | None]


def fit_grounding(corpus: Corpus, l2: float = 1.0) -> GroundingFit:
    """Train on ``corpus.train``, score model and distance-only rule on ``corpus.held_out``.

    Both parts must be non-empty. The model's provenance records the corpus, the rule's
    radii and every held-out accuracy, as the shipped weights file does.
    """
    radii = fit_distance_rule(corpus.train)
    provenance: dict[str, Any] = {
        "corpus_seed": corpus.seed,
        "l2": l2,
        "held_out_world": corpus.held_out_world,
        "train_examples": len(corpus.train),
        "held_out_examples": len(corpus.held_out),
        "human_examples": int(corpus.train.human.sum() + corpus.held_out.human.sum()),
        "distance_rule_radius_m": radii,
    }
    model = train(corpus.train, l2, provenance)
    model_scores = evaluate(model, corpus.held_out)
    rule_scores = evaluate_distance_rule(radii, corpus.held_out)
    human = corpus.held_out.where(corpus.held_out.human)
    human_scores = {
        "model": evaluate(model, human)["all"] if len(human) else None,
        "distance_only": evaluate_distance_rule(radii, human)["all"] if len(human) else None,
    }
    provenance.update(
        held_out_accuracy=model_scores,
        distance_only_accuracy=rule_scores,
        held_out_human_accuracy=human_scores,
    )
    return GroundingFit(
        GroundingModel(model.weights, model.feature_names, provenance),
        corpus.seed,
        len(corpus.train),
        len(corpus.held_out),
        corpus.held_out_world,
        _counts(corpus.held_out, model_scores),
        model_scores,
        rule_scores,
        human_scores,
    )


def _counts(examples: Examples, scores: dict[str, float]) -> dict[str, int]:
    """Examples per scored relation, and in all."""
    counts = {r: int(np.sum(examples.relation == r)) for r in RELATIONS if r in scores}
    return counts | {"all": len(examples)}

"""Training the G³ grounding model (``semantic-maps train-grounding``) and the
distance-only rule it is compared with.

The corpus comes from ``core.language.training.corpus`` (held-out world: ``offices``); the model
is fitted by maximum likelihood per relation (``core.language.grounding.train``) and written to a
versioned weights file with its provenance and held-out accuracy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.language.grounding import RELATIONS, evaluate, train
from core.language.training.corpus import Corpus, Examples, build_corpus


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


def main_train(out: Path, seed: int = 0, l2: float = 1.0) -> tuple[int, str]:
    """Build the corpus, train, compare with the distance-only rule, write weights to ``out``.

    Returns the exit code and a printable report of held-out accuracy per relation.
    """
    corpus = build_corpus(seed)
    if len(corpus.train) == 0 or len(corpus.held_out) == 0:
        return 1, "grounding corpus is empty: no sample tour worlds found"
    radii = fit_distance_rule(corpus.train)
    provenance = {
        "corpus_seed": seed,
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
    model = type(model)(model.weights, model.feature_names, provenance)
    model.save(out)
    return 0, _report(corpus, model_scores, rule_scores, human_scores, out)


def _report(corpus: Corpus, model: dict, rule: dict, human: dict, out: Path) -> str:
    lines = [
        f"grounding corpus (seed {corpus.seed}): {len(corpus.train)} training examples, "
        f"{len(corpus.held_out)} held out (world {corpus.held_out_world!r})",
        f"{'relation':<14} {'n':>5} {'model':>7} {'distance-only':>14}",
    ]
    for relation in [*RELATIONS, "all"]:
        if relation in model:
            n = (
                int(np.sum(corpus.held_out.relation == relation))
                if relation != "all"
                else len(corpus.held_out)
            )
            lines.append(f"{relation:<14} {n:>5} {model[relation]:>7.3f} {rule[relation]:>14.3f}")
    if human["model"] is not None:
        lines.append(
            f"held-out guide narration: model {human['model']:.3f}, "
            f"distance-only {human['distance_only']:.3f}"
        )
    lines.append(f"weights written to {out}")
    return "\n".join(lines)

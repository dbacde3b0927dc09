"""The G³ grounding model for allocentric descriptions (paper 4.3.1, eqs. 14-19).

One log-linear factor per relation (eq. 17): p(φ=T | s) = sigmoid(w_r · t(s)), where s are
the features of the path robot → landmark → figure (``core.language.grounding_features``) and t(s)
the model's terms: every feature and every product of two of them (``terms``). The products
let one factor say "ahead of the robot *and* past the landmark", which a weight per feature
cannot (held-out accuracy: the weights file's provenance). Scoring does not build the term
matrix: w_r · t(s) = a_r · s + s · B_r s (``quadratic_form``), equal to ~1e-15 and several
times cheaper; training fits on ``terms`` (``reference_probability`` is the formula so
written). The figure likelihood of every node marginalizes the landmark (eq. 19):
p(f_j) = Σ_l p(φ=T | f_j, l, path) p(l).

Weights are learned (``train``: maximum likelihood with an L2 penalty, Newton/IRLS) from
the corpus of ``core.language.training.corpus`` and shipped in ``grounding_weights.json``; the
command that writes that file is ``semantic-maps train-grounding``
(``core.language.training.fitting.fit_grounding``).
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from core.errors import SemanticMapsError
from core.language import lexicon
from core.language.grounding_features import FEATURE_NAMES, landmarks_features
from core.language.grounding_graph import (
    GroundingGraph,
    shortest_path_forest,
    shortest_path_tree,
)
from core.language.lexicon import RELATIONS

DEFAULT_WEIGHTS = Path(__file__).parent / "training" / "grounding_weights.json"
WEIGHTS_FORMAT = "semantic-maps-grounding-weights"
WEIGHTS_VERSION = 2  # 2: weights over the quadratic terms
MIN_LANDMARK_P = 1e-3  # landmarks below this (relative to the largest) are skipped
# A guide names a landmark in view: the nearer a node with the landmark's label is to where
# the words were said, the likelier it is meant, by exp(-distance / LANDMARK_SCALE_M). The
# engine weighs landmark candidates so, and the training corpus draws landmark nodes so.
LANDMARK_SCALE_M = 10.0


class GroundingError(SemanticMapsError):
    """An unknown relation, or a grounding weights file that cannot be used."""


@functools.lru_cache(maxsize=256)  # asked several times per grounding, of a few phrases
def canonical_relation(relation: str) -> str:
    """The canonical relation for a relation phrase ("down from" -> "down"), read as the
    parser reads it (``core.language.lexicon``); GroundingError when the model has none."""
    canonical = lexicon.canonical_relation(relation)
    if canonical is None:
        raise GroundingError(
            f"unknown spatial relation {relation!r}; known: " + ", ".join(RELATIONS)
        )
    return canonical


_PAIRS = np.triu_indices(len(FEATURE_NAMES) - 1)
_PAIRS = (_PAIRS[0] + 1, _PAIRS[1] + 1)  # skip the bias column
N_TERMS = len(FEATURE_NAMES) + len(_PAIRS[0])


def terms(features: np.ndarray) -> np.ndarray:
    """The model's terms (m, N_TERMS) of feature rows (m, N_FEATURES): the features (bias
    first), then the product of every pair of non-bias features (squares included)."""
    x = np.atleast_2d(np.asarray(features, dtype=float))
    i, j = _PAIRS
    return np.hstack([x, x[:, i] * x[:, j]])


def quadratic_form(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weights (N_TERMS,) over ``terms`` as a linear part ``a (N_FEATURES,)`` and an upper
    triangular ``B (N_FEATURES, N_FEATURES)``: ``terms(x) @ w == x @ a + x @ B @ x`` per
    row, without building the (m, N_TERMS) term matrix (equal to rounding, ~1e-15)."""
    w = np.asarray(w, dtype=float)
    linear = w[: len(FEATURE_NAMES)].copy()
    upper = np.zeros((len(FEATURE_NAMES), len(FEATURE_NAMES)))
    upper[_PAIRS] = w[len(FEATURE_NAMES) :]
    return linear, upper


def reference_probability(w: np.ndarray, features: np.ndarray) -> np.ndarray:
    """sigmoid(terms(features) @ w): the model's formula as written (and trained), which
    ``GroundingModel.probability`` evaluates as a quadratic form."""
    return _sigmoid(terms(features) @ w)


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))


@dataclass(frozen=True)
class GroundingModel:
    """Per-relation weights ``weights[relation] (N_TERMS,)`` over the ``terms`` of
    ``feature_names``."""

    weights: dict[str, np.ndarray]
    feature_names: tuple[str, ...] = FEATURE_NAMES
    provenance: dict[str, Any] = field(default_factory=dict)
    _forms: dict[str, tuple[np.ndarray, np.ndarray]] = field(
        init=False, repr=False, compare=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        if tuple(self.feature_names) != FEATURE_NAMES:
            raise GroundingError(
                "grounding weights were trained on other features "
                f"({len(self.feature_names)} names); retrain them"
            )
        for relation, w in self.weights.items():
            if np.shape(w) != (N_TERMS,) or not np.all(np.isfinite(w)):
                raise GroundingError(f"weights for {relation!r} must be {N_TERMS} finite numbers")
            self._forms[relation] = quadratic_form(w)

    def probability(self, relation: str, features: np.ndarray) -> np.ndarray:
        """p(φ=T | s) for feature rows ``features (m, N_FEATURES)``."""
        relation = canonical_relation(relation)
        if relation not in self.weights:
            raise GroundingError(f"no weights for relation {relation!r}")
        linear, upper = self._forms[relation]
        x = np.atleast_2d(np.asarray(features, dtype=float))
        return _sigmoid(x @ linear + np.einsum("ij,ij->i", x @ upper, x))

    def form(self, relation: str) -> tuple[np.ndarray, np.ndarray]:
        """The relation's weights as ``quadratic_form`` (linear, upper): what scores it."""
        return self._forms[canonical_relation(relation)]

    def figure_likelihoods(
        self,
        relation: str,
        graph: GroundingGraph,
        robot_node: int,
        robot_heading_rad: float | None,
        p_landmark: np.ndarray,
    ) -> np.ndarray:
        """p(f_j) (n,) in [0, 1] for every node as the figure (eq. 19).

        ``p_landmark (n,)`` are landmark likelihoods (normalized label distributions; they
        are normalized again here). A missing heading falls back to the node's heading.
        """
        p_l = np.asarray(p_landmark, dtype=float)
        if p_l.shape != (graph.n_nodes,) or np.any(p_l < 0) or not np.all(np.isfinite(p_l)):
            raise GroundingError(f"p_landmark must be {graph.n_nodes} non-negative numbers")
        relation = canonical_relation(relation)
        result = np.zeros(graph.n_nodes)
        if p_l.sum() <= 0.0:
            return result
        p_l = p_l / p_l.sum()
        heading = self._heading(graph, robot_node, robot_heading_rad)
        robot_tree = shortest_path_tree(graph, robot_node)
        reachable = np.isfinite(robot_tree.dist_m)
        landmarks = np.flatnonzero((p_l >= MIN_LANDMARK_P * p_l.max()) & reachable)
        if len(landmarks) == 0:
            return result
        trees = shortest_path_forest(graph, landmarks)
        rows = landmarks_features(graph, robot_node, heading, trees, robot_tree.dist_m)
        p = self.probability(relation, rows.reshape(-1, rows.shape[-1])).reshape(rows.shape[:2])
        result = p_l[landmarks] @ p
        return np.clip(np.where(reachable, result, 0.0), 0.0, 1.0)

    @staticmethod
    def _heading(graph: GroundingGraph, node: int, heading_rad: float | None) -> float:
        if heading_rad is not None:
            return float(heading_rad)
        return 0.0 if graph.heading_rad is None else float(graph.heading_rad[node])

    def save(self, path: str | Path) -> None:
        """Write the versioned JSON weights file."""
        data = {
            "format": WEIGHTS_FORMAT,
            "version": WEIGHTS_VERSION,
            "feature_names": list(self.feature_names),
            "weights": {r: [round(float(x), 6) for x in w] for r, w in self.weights.items()},
            "provenance": self.provenance,
        }
        Path(path).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path: str | Path) -> GroundingModel:
        """Read a weights file written by ``save``; GroundingError if it is not one."""
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            if data.get("format") != WEIGHTS_FORMAT or data.get("version") != WEIGHTS_VERSION:
                raise GroundingError(f"not a {WEIGHTS_FORMAT} v{WEIGHTS_VERSION} file")
            weights = {
                canonical_relation(r): np.array(w, dtype=float) for r, w in data["weights"].items()
            }
            return cls(weights, tuple(data["feature_names"]), dict(data.get("provenance", {})))
        except GroundingError as error:
            raise GroundingError(f"{path}: {error}") from None
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as error:
            raise GroundingError(f"{path}: cannot read grounding weights ({error})") from error


def load_default() -> GroundingModel:
    """The shipped trained weights (``training/grounding_weights.json``)."""
    return GroundingModel.load(DEFAULT_WEIGHTS)


def fit_logistic(X: np.ndarray, y: np.ndarray, l2: float = 1.0, iterations: int = 50) -> np.ndarray:
    """Maximum likelihood weights (F,) of sigmoid(X w) for labels y (m,), L2 penalty
    ``l2 / 2 |w|²`` on all but the first (bias) column, by Newton/IRLS."""
    X, y = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
    penalty = np.full(X.shape[1], float(l2))
    penalty[0] = 1e-6
    w = np.zeros(X.shape[1])
    for _ in range(iterations):
        p = _sigmoid(X @ w)
        gradient = X.T @ (p - y) + penalty * w
        hessian = (X * (p * (1 - p))[:, None]).T @ X + np.diag(penalty)
        step = np.linalg.solve(hessian, gradient)
        w -= step
        if np.max(np.abs(step)) < 1e-8:
            break
    return w


def train(
    examples: Any, l2: float = 1.0, provenance: dict[str, Any] | None = None
) -> GroundingModel:
    """One logistic factor per relation from ``examples`` (``grounding_corpus.Examples``)."""
    weights = {}
    for relation in RELATIONS:
        mask = examples.relation == relation
        if np.count_nonzero(mask) == 0:
            continue
        weights[relation] = fit_logistic(terms(examples.features[mask]), examples.label[mask], l2)
    return GroundingModel(weights, FEATURE_NAMES, dict(provenance or {}))


def evaluate(model: GroundingModel, examples: Any) -> dict[str, float]:
    """Accuracy (p ≥ 0.5 vs label) per relation present in ``examples``, and "all"."""
    correct = np.zeros(len(examples.label), dtype=bool)
    scores = {}
    for relation in RELATIONS:
        mask = examples.relation == relation
        if relation not in model.weights or not np.any(mask):
            continue
        predicted = model.probability(relation, examples.features[mask]) >= 0.5
        correct[mask] = predicted == examples.label[mask]
        scores[relation] = float(np.mean(correct[mask]))
    scores["all"] = float(np.mean(correct)) if len(correct) else float("nan")
    return scores

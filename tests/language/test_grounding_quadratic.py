"""The G³ model's scoring without the term matrix, on feature rows of a real route graph.

``GroundingModel.probability`` evaluates ``sigmoid(terms(x) @ w)`` as a quadratic form;
``reference_probability`` keeps the formula as written (and trained). The rows come from
the offices world's route topology (``core.language.training.worlds``), the graph the
training corpus is built on, with the landmarks the engine would weigh: nodes near the robot.
"""

from __future__ import annotations

import numpy as np
import pytest

from core.language.grounding import (
    N_TERMS,
    RELATIONS,
    GroundingModel,
    load_default,
    quadratic_form,
    reference_probability,
    terms,
)
from core.language.grounding_features import FEATURE_NAMES, batch_features, landmarks_features
from core.language.grounding_graph import shortest_path_tree
from core.language.training.worlds import TourWorld, load_tour_worlds


@pytest.fixture(scope="module")
def world() -> TourWorld:
    [(tw, _)] = load_tour_worlds(only={"offices"})
    return tw


def feature_rows(tw: TourWorld) -> list[np.ndarray]:
    """(landmarks, n, N_FEATURES) per robot node (every 7th): landmarks within 12 m."""
    graph, result = tw.graph, []
    for robot in range(0, graph.n_nodes, 7):
        robot_tree = shortest_path_tree(graph, robot)
        near = np.flatnonzero(np.linalg.norm(graph.xy_m - graph.xy_m[robot], axis=1) <= 12.0)
        trees = [shortest_path_tree(graph, int(lm)) for lm in near]
        heading = float(tw.heading_rad[robot])
        result.append(landmarks_features(graph, robot, heading, trees, robot_tree.dist_m))
    return result


def test_quadratic_form_is_the_term_weights() -> None:
    rng = np.random.default_rng(0)
    w = rng.normal(size=N_TERMS)
    x = np.column_stack([np.ones(50), rng.normal(size=(50, len(FEATURE_NAMES) - 1))])
    linear, upper = quadratic_form(w)
    assert np.all(np.tril(upper, -1) == 0.0) and np.all(upper[0] == 0.0)
    assert np.all(upper[:, 0] == 0.0)
    quadratic = x @ linear + np.einsum("ij,ij->i", x @ upper, x)
    np.testing.assert_allclose(quadratic, terms(x) @ w, rtol=1e-13, atol=1e-12)


def test_probability_matches_the_term_matrix_formula_on_real_rows(
    world: TourWorld,
) -> None:
    model = load_default()
    rows = np.concatenate([r.reshape(-1, r.shape[-1]) for r in feature_rows(world)])
    assert len(rows) > 10_000  # every robot node of the sample, all its landmarks and figures
    for relation in RELATIONS:
        fast = model.probability(relation, rows)
        slow = reference_probability(model.weights[relation], rows)
        assert fast.shape == slow.shape == (len(rows),)
        assert np.max(np.abs(fast - slow)) <= 1e-12, relation
        assert 0.01 < np.mean(slow >= 0.5) < 0.99  # the rows span both answers
    assert np.array_equal(model.probability("near", rows[0]), model.probability("near", rows[:1]))


def test_landmarks_features_are_the_per_landmark_features(world: TourWorld) -> None:
    graph = world.graph
    robot = graph.n_nodes // 2
    robot_tree = shortest_path_tree(graph, robot)
    landmarks = [robot, robot + 3, 0, graph.n_nodes - 1, robot - 5]
    trees = [shortest_path_tree(graph, lm) for lm in landmarks]
    heading = float(world.heading_rad[robot])
    together = landmarks_features(graph, robot, heading, trees, robot_tree.dist_m)
    for tree, rows in zip(trees, together):
        alone = batch_features(graph, robot, heading, tree, robot_tree.dist_m)
        assert rows.tobytes() == alone.tobytes()  # bit for bit: training uses batch_features


def test_models_built_in_code_score_alike() -> None:
    model = load_default()
    copy = GroundingModel(dict(model.weights), model.feature_names, model.provenance)
    x = np.column_stack([np.ones(5), np.linspace(-1.0, 1.0, 5 * 19).reshape(5, 19)])
    assert np.array_equal(copy.probability("past", x), model.probability("past", x))
    assert copy == model  # the scoring form is derived, not part of the model's identity

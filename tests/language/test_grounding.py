"""The G³ grounding model: path features, eq. 19 marginalization, weights files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from core.errors import SemanticMapsError
from core.language.grounding import (
    N_TERMS,
    RELATIONS,
    GroundingError,
    GroundingModel,
    canonical_relation,
    fit_logistic,
    load_default,
    terms,
)
from core.language.grounding_features import (
    FEATURE_NAMES,
    batch_features,
    path_features,
    way_past_figure,
)
from core.language.grounding_graph import (
    GroundingGraph,
    astar_path,
    shortest_path_tree,
    way_ahead,
)


def corridor(n: int = 21, spacing_m: float = 2.0) -> GroundingGraph:
    """A straight corridor along +x: node i at (i * spacing, 0)."""
    xy = np.stack([np.arange(n) * spacing_m, np.zeros(n)], axis=1)
    return GroundingGraph(xy, tuple((i, i + 1) for i in range(n - 1)))


def one_hot(n: int, *nodes: int) -> np.ndarray:
    p = np.zeros(n)
    p[list(nodes)] = 1.0 / len(nodes)
    return p


@pytest.fixture(scope="module")
def model() -> GroundingModel:
    return load_default()


def test_graph_precomputes_neighbours_and_is_frozen() -> None:
    graph = corridor(3)
    assert [(j, round(d, 6)) for j, d, _ in graph.neighbours[1]] == [(0, 2.0), (2, 2.0)]
    assert abs(graph.neighbours[1][0][2]) == pytest.approx(math.pi)
    with pytest.raises(ValueError):
        graph.xy_m[0, 0] = 5.0


def test_features_on_a_corridor_have_the_known_values() -> None:
    graph = corridor(11)
    tree_l = shortest_path_tree(graph, 5)
    rows = batch_features(graph, 0, 0.0, tree_l, shortest_path_tree(graph, 0).dist_m)
    f = dict(zip(FEATURE_NAMES, rows[9]))  # robot 0, landmark 5 (x=10), figure 9 (x=18)
    assert f["path_before_landmark_10m"] == pytest.approx(1.0)
    assert f["path_after_landmark_10m"] == pytest.approx(0.8)
    assert f["continue_cos"] == pytest.approx(1.0) and f["heading_to_figure_cos"] == 1.0
    assert f["turn_before_landmark_pi"] == 0.0 and f["turn_after_landmark_pi"] == 0.0
    assert f["beyond_landmark_10m"] == pytest.approx(0.8) and f["detour_10m"] == 0.0
    behind = dict(zip(FEATURE_NAMES, rows[2]))  # between robot and landmark: turn back
    assert behind["continue_cos"] == pytest.approx(-1.0)
    assert behind["turn_after_landmark_pi"] == pytest.approx(1.0)
    assert behind["detour_10m"] == pytest.approx(1.2)  # 10 + 6 - 4 m
    assert rows[5][FEATURE_NAMES.index("figure_is_landmark")] == 1.0
    way = rows[:, FEATURE_NAMES.index("way_past_figure_10m")]  # the corridor ends at x=20
    np.testing.assert_allclose(way, (20.0 - 2.0 * np.arange(11)) / 10.0)


def test_the_way_ahead_ends_where_the_nodes_along_the_line_of_sight_stop() -> None:
    # a corridor along +x to x=20, a turn up +y, and a separate stretch far on at x=40
    xy = np.array([[2.0 * k, 0.0] for k in range(11)] + [[20.0, 2.0 * k] for k in range(1, 6)])
    xy = np.vstack([xy, [[40.0, 0.0]]])
    along, way = way_ahead(xy, 2, 0.0)
    assert way[2:11].all() and not way[:2].any()  # ahead up to the corridor's end
    assert not way[-1]  # 20 m past a gap: another way
    past = way_past_figure(xy, 2, 0.0)
    assert past[10] == pytest.approx(0.0) and past[5] == pytest.approx(10.0)
    assert past[-1] == pytest.approx(-20.0)  # beyond the end
    # up the turn at the end: 10 m off the line, the band there 3 + 1.6 m wide
    assert past[15] == pytest.approx(10.0 - 4.6)


def random_graph(seed: int, n: int = 60) -> GroundingGraph:
    """Jittered grid with random diagonals: shortest paths are unique almost surely."""
    rng = np.random.default_rng(seed)
    side = int(math.sqrt(n))
    grid = np.array([(i % side, i // side) for i in range(side * side)], dtype=float) * 2.0
    xy = grid + rng.normal(0.0, 0.3, grid.shape)
    edges = [
        (i, j)
        for i in range(len(xy))
        for j in range(i + 1, len(xy))
        if np.hypot(*(grid[i] - grid[j])) < 2.9 and rng.random() < 0.7
    ]
    return GroundingGraph(xy, tuple(edges))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_astar_agrees_with_batch_dijkstra(seed: int) -> None:
    graph = random_graph(seed)
    robot, landmark, heading = 0, 27, 0.3
    tree_r, tree_l = shortest_path_tree(graph, robot), shortest_path_tree(graph, landmark)
    rows = batch_features(graph, robot, heading, tree_l, tree_r.dist_m)
    path_rl = astar_path(graph, robot, landmark)
    assert path_rl is not None
    checked = 0
    for figure in range(graph.n_nodes):
        path_lf = astar_path(graph, landmark, figure)
        if path_lf is None:
            assert not np.isfinite(tree_l.dist_m[figure])
            continue
        length = np.hypot(*np.diff(graph.xy_m[path_lf], axis=0).T).sum()
        assert length == pytest.approx(tree_l.dist_m[figure])
        expected = path_features(graph, heading, path_rl, path_lf, tree_r.dist_m[figure])
        np.testing.assert_allclose(rows[figure], expected, atol=1e-9)
        checked += 1
    assert checked > 40


def test_astar_returns_none_without_a_path() -> None:
    graph = GroundingGraph(np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0]]), ((0, 1),))
    assert astar_path(graph, 0, 2) is None and astar_path(graph, 0, 1) == [0, 1]


def test_down_favours_the_far_end_over_behind_the_robot(model: GroundingModel) -> None:
    graph = corridor()
    p = model.figure_likelihoods("down", graph, 10, 0.0, one_hot(21, 12, 13, 14, 15, 16))
    assert p[20] > 0.8 and p[2] < 0.4 and p[20] > p[2] + 0.5


def test_near_favours_nodes_close_to_the_landmark(model: GroundingModel) -> None:
    p = model.figure_likelihoods("near", corridor(), 0, 0.0, one_hot(21, 10))
    # within a few metres the figure may be the landmark's own place, so it need not peak
    # right beside it; beyond that, nearer is likelier
    assert p[13] > p[17] > p[20] and p[7] > p[4] > p[1]


def test_through_favours_the_far_side_of_the_room(model: GroundingModel) -> None:
    # robot 0 → door 1 → room 2-4 → far door 5 → figure 6; a side office 7 off door 1
    xy = np.array([[0, 0], [4, 0], [6, 0], [8, 0], [10, 0], [12, 0], [14, 0], [4, 4]], float)
    edges = ((0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (1, 7))
    p = model.figure_likelihoods("through", GroundingGraph(xy, edges), 0, 0.0, one_hot(8, 2, 3, 4))
    assert p[6] > 0.6 and p[6] > p[7] + 0.3


def test_across_favours_the_opposite_side_of_the_lobby(model: GroundingModel) -> None:
    # a 3x3 lobby (nodes 0-8, spacing 3 m) centred at (3, 3); robot west, doors east and south-west
    lobby = [(3.0 * (i % 3), 3.0 * (i // 3)) for i in range(9)]
    xy = np.array(lobby + [(-4.0, 3.0), (10.0, 3.0), (0.0, -4.0)])
    edges = [
        (i, j) for i in range(9) for j in range(i + 1, 9) if math.dist(lobby[i], lobby[j]) < 3.1
    ]
    edges += [(9, 3), (5, 10), (0, 11)]
    p = model.figure_likelihoods(
        "across", GroundingGraph(xy, tuple(edges)), 9, 0.0, one_hot(12, *range(9))
    )
    assert p[10] > 0.5 and p[10] > p[11] + 0.2


def test_away_from_favours_nodes_farther_than_the_robot(model: GroundingModel) -> None:
    p = model.figure_likelihoods("away from", corridor(), 10, math.pi, one_hot(21, 15))
    assert p[0] > 0.5 and p[0] > p[12] + 0.4


def test_likelihoods_are_probabilities_and_marginalize_landmarks(model: GroundingModel) -> None:
    graph = random_graph(3)
    n = graph.n_nodes
    for relation in RELATIONS:
        p_a = model.figure_likelihoods(relation, graph, 0, 0.0, one_hot(n, 20))
        p_b = model.figure_likelihoods(relation, graph, 0, 0.0, one_hot(n, 40))
        both = model.figure_likelihoods(relation, graph, 0, 0.0, one_hot(n, 20, 40))
        assert both.shape == (n,) and np.all((both >= 0.0) & (both <= 1.0))
        np.testing.assert_allclose(both, 0.5 * (p_a + p_b), atol=1e-12)


def test_zero_landmark_mass_and_unreachable_figures_give_zero(model: GroundingModel) -> None:
    graph = GroundingGraph(np.array([[0.0, 0.0], [2.0, 0.0], [9.0, 9.0]]), ((0, 1),))
    assert np.all(model.figure_likelihoods("near", graph, 0, 0.0, np.zeros(3)) == 0.0)
    assert model.figure_likelihoods("near", graph, 0, 0.0, one_hot(3, 1))[2] == 0.0


def test_relations_canonicalize_and_unknown_ones_raise(model: GroundingModel) -> None:
    assert canonical_relation("Down  from") == "down" and canonical_relation("beside") == "next to"
    with pytest.raises(GroundingError, match="unknown spatial relation 'under'"):
        model.figure_likelihoods("under", corridor(), 0, 0.0, one_hot(21, 3))
    assert issubclass(GroundingError, SemanticMapsError)


def test_weights_file_round_trips(model: GroundingModel, tmp_path: Path) -> None:
    path = tmp_path / "w.json"
    model.save(path)
    again = GroundingModel.load(path)
    assert set(again.weights) == set(RELATIONS)
    for relation in RELATIONS:
        np.testing.assert_allclose(again.weights[relation], model.weights[relation], atol=1e-6)
    assert again.provenance["corpus_seed"] == 0
    assert again.provenance["held_out_accuracy"]["all"] > 0.8


@pytest.mark.parametrize("change", ["format", "features", "weights", "json"])
def test_bad_weights_files_raise(model: GroundingModel, tmp_path: Path, change: str) -> None:
    path = tmp_path / "w.json"
    model.save(path)
    data = json.loads(path.read_text())
    if change == "format":
        data["version"] = 99
    elif change == "features":
        data["feature_names"] = data["feature_names"][:-1]
    elif change == "weights":
        data["weights"]["down"] = [1.0, 2.0]
    path.write_text("{not json" if change == "json" else json.dumps(data))
    with pytest.raises(GroundingError, match=str(path)):
        GroundingModel.load(path)
    with pytest.raises(GroundingError):
        GroundingModel.load(tmp_path / "missing.json")


def test_fit_logistic_recovers_the_generating_weights() -> None:
    rng = np.random.default_rng(0)
    X = np.column_stack([np.ones(20000), rng.normal(size=(20000, 2))])
    true_w = np.array([-0.5, 2.0, -1.0])
    y = rng.random(20000) < 1.0 / (1.0 + np.exp(-X @ true_w))
    np.testing.assert_allclose(fit_logistic(X, y, l2=1e-3), true_w, atol=0.1)


def test_terms_are_the_features_then_their_pairwise_products() -> None:
    x = np.arange(1.0, len(FEATURE_NAMES) + 1)  # bias column 1.0, then 2, 3, ...
    t = terms(x)[0]
    assert t.shape == (N_TERMS,) and N_TERMS == len(x) + (len(x) - 1) * len(x) // 2
    np.testing.assert_array_equal(t[: len(x)], x)
    assert t[len(x)] == 2.0 * 2.0 and t[len(x) + 1] == 2.0 * 3.0 and t[-1] == x[-1] ** 2

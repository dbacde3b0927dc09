"""The Stata floor-1 directions task: the real map as a lattice, the corpus's landmarks on
it, and the G³ follower scored beside the distance-only one (``eval-directions``)."""

from __future__ import annotations

import numpy as np
import pytest

from app.cli.main import main
from core.evaluation.stata_directions import (
    SUCCESS_M,
    Step,
    evaluate_directions,
    follow,
    g3_follower,
    landmark_object,
    read_directions,
)
from core.evaluation.stata_floor import floor_map
from core.language.grounding import load_default
from core.language.grounding_graph import shortest_path_tree
from core.language.stata_corpus import default_corpus_dir, read_corpus


@pytest.fixture(scope="module")
def floor():
    return floor_map(1)


@pytest.fixture(scope="module")
def sdcs():
    return read_corpus(default_corpus_dir())


def test_the_floor_is_one_connected_lattice_with_regions_and_objects(floor) -> None:
    assert floor.graph.n_nodes > 300
    assert np.all(np.isfinite(shortest_path_tree(floor.graph, 0).dist_m))
    steps = [np.hypot(*(floor.graph.xy_m[i] - floor.graph.xy_m[j])) for i, j in floor.graph.edges]
    assert max(steps) < 3.0  # lattice neighbours only (2.1 m, diagonals 3.0 m)
    assert len(floor.regions) == 22
    for name in ("elevator", "cafe", "stair", "gym", "123"):
        assert floor.objects[name]
    node = next(i for i, r in enumerate(floor.node_region) if r == "R19")
    assert floor.region_distance_m(node, "R19") == 0.0
    assert floor.region_distance_m(node, "R2") > SUCCESS_M


@pytest.mark.parametrize(
    ("phrase", "expected"),
    [
        ("the large print of windmills", "windmill"),
        ("a hanging concrete staircase", "stair"),
        ("a room with windows looking into a gym", "gym"),  # the most specific tag
        ('the room labeled "32-123"', "123"),
        ("two large white columns", "pillar"),
        ("your left", None),
    ],
)
def test_landmark_phrases_name_the_map_s_objects(floor, phrase, expected) -> None:
    assert landmark_object(phrase, floor) == expected


def test_every_subject_s_floor_1_routes_are_read_in_order(floor, sdcs) -> None:
    directions = read_directions(sdcs, floor)
    assert len(directions) == 150  # 15 subjects, 10 routes each
    first = directions[0]
    assert (first.start, first.goal) == ("R19", "R2")
    # "... toward the question mark sign ... until you see elevators": in the text's order
    names = [step.landmark_object for step in first.steps]
    assert names.index("question") < names.index("elevator")


def test_past_the_landmark_is_beyond_it_not_on_it(floor) -> None:
    model = load_default()
    robot = floor.region_node("R19")
    step = Step("elevator", "past")
    chosen = g3_follower(model)(floor, robot, None, step)
    dist = shortest_path_tree(floor.graph, robot).dist_m
    elevators = np.array(floor.objects["elevator"])
    nearest = elevators[np.argmin(dist[elevators])]
    assert chosen not in floor.objects["elevator"]
    assert dist[chosen] > dist[nearest]


def test_the_g3_follower_scores_beside_distance_only_and_staying(floor, sdcs) -> None:
    scores = evaluate_directions(sdcs, floor, load_default())
    by_name = {f.name: f for f in scores.followers}
    assert scores.directions == 150
    assert scores.model_sdcs == sum(count for _, count in scores.relations)
    assert dict(scores.relations)["past"] > 50
    assert by_name["stay"].success == 0.0  # no route starts within 10 m of its goal
    assert by_name["G3"].success >= by_name["distance only"].success > 0.4
    assert by_name["G3"].median_final_m <= by_name["distance only"].median_final_m
    # staying put ends at the start region
    direction = read_directions(sdcs, floor)[0]
    assert floor.node_region[follow(floor, direction, None)] == direction.start


def test_eval_directions_prints_the_three_followers(capsys) -> None:
    assert main(["eval-directions"]) == 0
    out = capsys.readouterr().out
    assert "150 directions" in out
    for name in ("G3", "distance only", "stay"):
        assert f"\n{name} " in out

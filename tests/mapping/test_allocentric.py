"""Allocentric and anticipatory descriptions on a hand-built corridor with the trained model."""

from __future__ import annotations

import numpy as np

from core.language.grounding import load_default
from core.language.grounding_graph import path_run
from core.language.parser import parse
from core.mapping.allocentric import (
    AllocentricGrounder,
    NoAllocentricGrounding,
    QueuedDescription,
)
from core.mapping.labels import NodeLabels, Vocabulary
from core.mapping.particles import Edge, Particle
from core.mapping.pose_graph import Constraint, PoseGraph

STEP = np.array([2.0, 0.0, 0.0])  # a node every 2 m, straight ahead
TURN = np.array([2.0, 0.0, np.pi / 2])  # 2 m ahead, then facing left: the next step goes left


def corridor_particle(nodes: int) -> Particle:
    """A straight corridor along +x, a node every 2 m."""
    particle = Particle(PoseGraph(np.zeros(3)), NodeLabels())
    particle.labels.add_node()
    for _ in range(1, nodes):
        extend(particle)
    return particle


def lab_down_the_hallway(vocabulary: Vocabulary) -> Particle:
    """A 4-node corridor, the hallway named at node 2, and "The lab is down the hallway"
    queued as said at node 3."""
    particle = corridor_particle(4)
    particle.labels.observe(2, vocabulary.index("hallway"), 1.0)
    particle.queue.append(describe("The lab is down the hallway", node=3))
    return particle


def extend(particle: Particle, step: np.ndarray = STEP) -> int:
    j = particle.labels.node_count
    particle.pose_graph.add_node(Constraint(j - 1, j, step, np.eye(3) * 1e-4))
    particle.labels.add_node()
    particle.add_edge(Edge.between(j - 1, j, "temporal"))
    return j


def describe(text: str, node: int) -> QueuedDescription:
    (clause,) = parse(text).clauses
    return QueuedDescription(clause, text, node)


def walk(
    grounder: AllocentricGrounder, particle: Particle, steps: list[np.ndarray]
) -> list[tuple[int, list]]:
    """Extend the map step by step, retrying the queue at every new node."""
    return [
        (node, grounder.retry(particle, node))
        for node in (extend(particle, step) for step in steps)
    ]


def test_anticipatory_description_waits_until_the_robot_has_passed_the_place() -> None:
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = lab_down_the_hallway(vocabulary)
    # down the corridor (nodes 4-11), then a left turn at node 12 into a room (13-26)
    results = walk(grounder, particle, [STEP] * 8 + [TURN] + [STEP] * 14)
    applied_at = [node for node, applied in results if applied]
    assert len(applied_at) == 1 and particle.queue == []
    assert applied_at[0] > 13  # not while the corridor went on, nor on entering the room
    (grounding,) = [g for _, applied in results for g in applied]
    assert grounding.best_node >= 12  # the room beyond the hallway
    lab = vocabulary.find("lab")
    evidence = particle.labels.evidence(len(vocabulary))[:, lab]
    assert evidence[grounding.best_node] >= 0.2
    assert np.all(evidence[:12] == 0)  # the hallway itself is not the lab


def test_a_landmark_never_named_is_the_place_the_guide_stands_in() -> None:
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = corridor_particle(4)
    particle.queue.append(describe("The lab is down the hallway", node=3))
    assert grounder.retry(particle, 3) == []  # nothing past the hallway yet
    results = walk(grounder, particle, [STEP] * 4 + [TURN] + [STEP] * 14)
    (grounding,) = [g for _, applied in results for g in applied]
    assert grounding.best_node >= 8  # where the corridor the guide stood in turned


def corridor_then_room(vocabulary: Vocabulary, text: str) -> Particle:
    """A corridor (nodes 0-7), a left turn at node 8, a room beyond (8-12); the guide said
    ``text`` at node 3."""
    particle = corridor_particle(4)
    particle.queue.append(describe(text, node=3))
    for step in [STEP] * 4 + [TURN] + [STEP] * 4:
        extend(particle, step)
    return particle


def test_a_place_already_named_so_is_the_likelier_figure() -> None:
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = corridor_then_room(vocabulary, "The lab is down the hallway")
    for node, label in ((0, "kitchen"), (1, "hallway")):  # other names the guide used
        particle.labels.observe(node, vocabulary.index(label), 1.0)
    plain = grounder._fit(particle, particle.queue[0]).likelihoods
    named = int(np.argsort(plain)[-3])  # a good fit, but not the best one
    particle.labels.observe(named, vocabulary.index("lab"), 1.0)
    assert int(np.argmax(grounder._fit(particle, particle.queue[0]).likelihoods)) == named


def test_a_place_labelled_otherwise_is_a_poorer_figure_than_an_unnamed_one() -> None:
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = corridor_then_room(vocabulary, "The lab is down the hallway")
    particle.labels.observe(0, vocabulary.index("hallway"), 1.0)
    plain = grounder._fit(particle, particle.queue[0]).likelihoods
    for node in range(8, 13):  # the whole room: evidence (not heard there) of a kitchen
        particle.labels.observe(node, vocabulary.index("kitchen"), 1.0, direct=False)
    kitchen = grounder._fit(particle, particle.queue[0]).likelihoods
    # p(lab), a label not yet heard, there falls from an unnamed node's 0.2 / 0.6 (hallway,
    # kitchen, a new one) to 0.2 / 1.6; the rest of the model barely moves
    np.testing.assert_allclose(kitchen[9:13], plain[9:13] * (0.2 / 1.6) / (0.2 / 0.6), rtol=0.03)
    assert kitchen.max() < plain.max()


def test_the_place_ends_where_the_path_turns() -> None:
    xy = np.array([[0, 0], [2, 0], [4, 0], [6, 0], [6, 2], [6, 4], [8, 4]], dtype=float)
    assert path_run(xy, 1).tolist() == [True, True, True, True, False, False, False]
    assert path_run(xy, 5).tolist() == [False, False, False, True, True, True, False]


def test_equal_particles_share_the_grounding_work() -> None:
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    first = corridor_then_room(vocabulary, "The gym is down the hall")
    second = first.copy()
    a = grounder._fit(first, first.queue[0]).likelihoods
    b = grounder._fit(second, second.queue[0]).likelihoods
    np.testing.assert_array_equal(a, b)
    assert len(grounder._cache) == 1
    # "down the hall" from node 3: the room ahead, not the corridor behind the robot
    assert a[10] > 0.2 and np.all(a[:8] == 0)


def test_particles_whose_evidence_differs_anywhere_do_not_share_the_work() -> None:
    """Equal columns of the description's labels and equal totals are not enough: Σα sums
    every column, and the same total from other parts need not be the same float."""
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    first = corridor_then_room(vocabulary, "The gym is down the hall")
    second, third = first.copy(), first.copy()
    kitchen, office = vocabulary.index("kitchen"), vocabulary.index("office")
    for particle, label in ((second, kitchen), (third, office)):  # the same totals, row 5
        particle.labels.observe(5, label, 0.5, direct=False)
    for particle in (first, second, third):
        fit = grounder._fit(particle, particle.queue[0])
        assert fit is not None and fit.likelihoods[10] > 0.2
    assert len(grounder._cache) == 3
    assert grounder._fit(third.copy(), third.queue[0]) is grounder._fit(third, third.queue[0])


def test_baseline_drops_allocentric_language() -> None:
    particle = corridor_particle(3)
    particle.queue.append(describe("The gym is down the hall", node=1))
    assert NoAllocentricGrounding().retry(particle, 2) == [] and particle.queue == []


RIGHT = np.array([2.0, 0.0, -np.pi / 2])  # 2 m ahead, then facing right
AROUND = np.array([0.0, 0.0, np.pi])  # turn on the spot


def named_walk(
    grounder: AllocentricGrounder,
    particle: Particle,
    vocabulary: Vocabulary,
    steps: list[np.ndarray],
    names: dict[int, str],
) -> list:
    """Extend the map step by step; node k hears "this is the <names[k]>" as it is added."""
    applied = []
    for step in steps:
        node = extend(particle, step)
        if node in names:
            particle.labels.observe(node, vocabulary.index(names[node]), 1.0)
        applied += grounder.retry(particle, node)
    return applied


def test_a_place_never_reached_stays_queued_instead_of_landing_on_its_neighbours() -> None:
    # a corridor (0-5, "hallway" at 1), a left turn into Carrie's office (6-8), where the
    # guide names it and says the conference room is next to it; the robot turns around,
    # comes back out and walks on down the corridor, never entering the conference room
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = corridor_particle(6)
    particle.labels.observe(1, vocabulary.index("hallway"), 1.0)
    named_walk(grounder, particle, vocabulary, [TURN, STEP, STEP], {8: "carrie's office"})
    particle.queue.append(describe("The conference room is next to Carrie's office", node=8))
    steps = [AROUND, STEP, STEP, RIGHT] + [STEP] * 12
    assert named_walk(grounder, particle, vocabulary, steps, {}) == []
    assert [d.text for d in particle.queue] == ["The conference room is next to Carrie's office"]
    column = vocabulary.find("conference room")
    assert column is None or not particle.labels.evidence(len(vocabulary))[:, column].any()


def test_a_second_instance_across_open_ground_is_not_the_one_behind() -> None:
    # an entrance corridor along +x (0-3, named at 1), a left turn into 30 m of open ground
    # along +y (4-18), where the guide says "The entrance is across the courtyard" at node 5;
    # the second entrance on the far side is named at 19, then the robot turns right into it
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = corridor_particle(4)
    particle.labels.observe(1, vocabulary.index("entrance"), 1.0)
    named_walk(grounder, particle, vocabulary, [TURN, STEP], {5: "courtyard"})
    particle.queue.append(describe("The entrance is across the courtyard", node=5))
    steps = [STEP] * 14 + [RIGHT] + [STEP] * 6
    (grounding,) = named_walk(grounder, particle, vocabulary, steps, {19: "entrance"})
    assert grounding.applied_at_node >= 19  # not before the far side was reached
    assert 17 <= grounding.best_node <= 21
    deltas = grounding.deltas()
    assert not deltas[:5].any()  # nothing for the entrance behind the robot
    assert deltas.sum() > 0.2


def test_a_place_named_otherwise_is_not_the_figure() -> None:
    # "The lab is down the hallway": the first room off the corridor was named the kitchen
    # as the robot looked in; the lab is the room at the end of the corridor
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = lab_down_the_hallway(vocabulary)
    # nodes 4-7 down the corridor, 8-10 into the kitchen and about, 11-15 on down the
    # corridor, 16-20 the room at its end
    steps = [STEP] * 4 + [TURN, STEP, AROUND, TURN] + [STEP] * 5 + [TURN] + [STEP] * 4
    (grounding,) = named_walk(grounder, particle, vocabulary, steps, {9: "kitchen"})
    xy = particle.pose_graph.poses()[:, :2]
    kitchen = np.linalg.norm(xy - xy[9], axis=1)[: len(grounding.deltas())]
    assert not grounding.deltas()[kitchen <= 3.0].any()
    assert grounding.best_node >= 16  # the room at the end, not the corridor on the way
    assert grounding.applied_at_node >= 17

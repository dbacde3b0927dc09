"""The figure as a place not yet in the map (the frontier), and where a figure may be."""

from __future__ import annotations

import numpy as np

from core.language.grounding import load_default
from core.mapping.allocentric import AllocentricGrounder, Grounding, _Fit
from core.mapping.figure_places import (
    figure_places,
    place_posterior,
    short_of_the_end,
    with_frontier,
)
from core.mapping.labels import Vocabulary
from tests.mapping.test_allocentric import (
    AROUND,
    STEP,
    TURN,
    corridor_particle,
    describe,
    extend,
    lab_down_the_hallway,
    named_walk,
)


def test_the_frontier_is_one_step_ahead_of_the_newest_node() -> None:
    poses = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, np.pi / 2]])
    extended, edges = with_frontier(poses, ((0, 1),))
    np.testing.assert_allclose(extended[2], [2.0, 2.0, np.pi / 2])
    assert edges == ((0, 1), (1, 2))
    np.testing.assert_array_equal(extended[:2], poses)


def test_through_the_door_the_unseen_place_beyond_it_is_the_figure_not_the_one_behind() -> None:
    # a corridor along +x: an elevator lobby named at node 1, a door named at node 9 where
    # the guide says "The elevator lobby is through the entrance"; the robot then turns
    # through the door (node 10) and on (11-14)
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = corridor_particle(2)
    particle.labels.observe(1, vocabulary.index("elevator lobby"), 1.0)
    named_walk(grounder, particle, vocabulary, [STEP] * 8, {9: "entrance"})
    description = describe("The elevator lobby is through the entrance", node=9)
    particle.queue.append(description)
    fits = []
    for step in [TURN] + [STEP] * 4:
        node = extend(particle, step)
        fits.append((node, grounder._fit(particle, description)))
        assert grounder.retry(particle, node) == []  # still waiting
    for _, fit in fits:
        assert not fit.likelihoods[:10].any()  # never the lobby behind, nor the door
    node, fit = fits[1]  # just through the door: nothing in the map fits, the unseen does
    assert fit.frontier > 0.3 and fit.likelihoods.max() < fit.frontier
    # the rule: a confident fit (node 11, the robot at 14) waits while the unseen fits better
    one, place = 0.5 * (np.arange(15) == 11), np.zeros(15, dtype=bool)
    assert grounder._settled(_Fit(one, place, 0.0, xy=np.zeros((15, 2))), description, 14)
    assert not grounder._settled(_Fit(one, place, 0.6, xy=np.zeros((15, 2))), description, 14)


def test_a_place_named_otherwise_or_passed_before_the_words_is_not_a_figure() -> None:
    xy = np.array([[2.0 * k, 0.0] for k in range(10)])
    spoken = np.arange(10) == 7  # node 7 heard a label, not the figure's
    named = np.zeros(10, dtype=bool)
    run = np.zeros(10, dtype=bool)
    run[4:6] = True
    allowed = figure_places(xy, spoken, named, said=5, run=run, relation="down")
    assert not allowed[:6].any()  # reached before the words (and the way the robot came)
    assert not allowed[6:9].any()  # within 3 m of node 7, named something else
    assert allowed[9]


def test_a_description_settles_when_nothing_unseen_fits_better() -> None:
    # "The lab is down the hallway" said at node 3; the corridor ends in a room (8-12) and
    # the robot turns around and walks back: the frontier then points back up the corridor
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = lab_down_the_hallway(vocabulary)
    steps = [STEP] * 4 + [TURN] + [STEP] * 4 + [AROUND] + [STEP] * 6
    applied = named_walk(grounder, particle, vocabulary, steps, {})
    assert len(applied) == 1 and particle.queue == []
    assert applied[0].best_node >= 8


def test_one_place_that_fits_keeps_its_likelihood_a_hallway_that_fits_shares_one_place() -> None:
    # nodes 2 m apart along a line; "the lobby is at the end of the hallway"
    xy = np.array([[2.0 * k, 0.0] for k in range(20)])
    description = describe("The lobby is at the end of the hallway", node=0)
    room = np.zeros(20)
    room[[18, 19]] = [0.99, 0.82]  # only the room fits: both its nodes are the figure's place
    posterior = place_posterior(xy, room, frontier=0.0)
    np.testing.assert_allclose(posterior[[18, 19]], 1.0)
    assert not posterior[:17].any()
    deltas = Grounding(description, room, 19, posterior).deltas()
    np.testing.assert_allclose(deltas[[18, 19]], [0.99, 0.82])  # the paper's Δα, unchanged
    # the hallway before it fits nearly as well: one place's worth of belief over all of it
    hallway = room.copy()
    hallway[2:18] = np.linspace(0.76, 0.98, 16)
    posterior = place_posterior(xy, hallway, frontier=0.0)
    deltas = Grounding(description, hallway, 19, posterior).deltas()
    assert deltas.sum() < 3.5 < hallway.sum() / 4  # three nodes a place, not sixteen
    assert deltas.max() < 0.25 and np.argmax(hallway) == 18
    # a place not yet in the map that fits as well takes its share of the belief
    with_unseen = place_posterior(xy, room, frontier=0.99)
    np.testing.assert_allclose(with_unseen[18], 0.5, atol=0.05)


def test_a_named_place_ahead_that_the_map_does_not_reach_yet_is_the_figure() -> None:
    # the lobby is named at node 1 of a corridor along +x; the robot goes round a block
    # (40 m east, 12 m north, 40 m west), turns south into the hallway that leads back to
    # the lobby and says "The lobby is down the hallway" with the lobby 10 m ahead, but the
    # map's only path to it the 90 m round the block; 4 m short of it the robot turns east
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = corridor_particle(2)
    particle.labels.observe(1, vocabulary.index("lobby"), 1.0)
    loop = [STEP] * 19 + [TURN] + [STEP] * 5 + [TURN] + [STEP] * 19 + [TURN, STEP]
    named_walk(grounder, particle, vocabulary, loop, {})
    said = particle.labels.node_count - 1
    particle.queue.append(describe("The lobby is down the hallway", node=said))
    applied = named_walk(grounder, particle, vocabulary, [STEP, TURN] + [STEP] * 4, {})
    (grounding,) = applied
    xy = particle.pose_graph.poses()[:, :2]
    np.testing.assert_allclose(xy[said], [2.0, 10.0], atol=1e-6)
    assert np.linalg.norm(xy[grounding.best_node] - xy[1]) <= 3.0  # the lobby named before
    deltas = grounding.deltas()
    lobby = np.linalg.norm(xy[: len(deltas)] - xy[1], axis=1) <= 3.0
    assert deltas[lobby].sum() > 0.2 and not deltas[~lobby].any()


def test_at_the_end_of_a_long_hallway_the_nodes_well_before_its_end_are_not_the_figure() -> None:
    # a 40 m hallway along +x (nodes 0-20), and a room 8 m off to its side at x = 10
    xy = np.vstack([[[2.0 * k, 0.0] for k in range(21)], [[10.0, 8.0]]])
    short = short_of_the_end(xy, said=0, heading_rad=0.0)
    assert short[:16].all()  # 31 m or more before the end at 40 m
    assert not short[16:21].any()  # the last 9 m: at the end
    assert not short[21]  # not on the way: the relation decides
    # as the map grows along the way, the end moves on with it
    assert short_of_the_end(xy[:11], said=0, heading_rad=0.0).sum() == 6

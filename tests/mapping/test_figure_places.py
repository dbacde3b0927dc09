"""The figure as a place not yet in the map (the frontier), and where a figure may be."""

from __future__ import annotations

import numpy as np

from core.language.grounding import load_default
from core.mapping.allocentric import AllocentricGrounder, _Fit
from core.mapping.figure_places import figure_places, with_frontier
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
    assert grounder._settled(_Fit(one, place, frontier=0.0), description, 14)
    assert not grounder._settled(_Fit(one, place, frontier=0.6), description, 14)


def test_a_place_named_otherwise_or_passed_before_the_words_is_not_a_figure() -> None:
    xy = np.array([[2.0 * k, 0.0] for k in range(10)])
    heard = tuple(frozenset({0}) if k == 7 else frozenset() for k in range(10))
    named = np.zeros(10, dtype=bool)
    run = np.zeros(10, dtype=bool)
    run[4:6] = True
    allowed = figure_places(xy, heard, named, said=5, run=run, relation="down")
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

"""Allocentric and anticipatory descriptions on a hand-built corridor with the trained model."""

from __future__ import annotations

import numpy as np

from core.allocentric import AllocentricGrounder, NoAllocentricGrounding, QueuedDescription
from core.grounding import load_default
from core.labels import NodeLabels, Vocabulary
from core.parser import parse
from core.particles import Edge, Particle
from core.pose_graph import Constraint, PoseGraph

STEP = np.array([2.0, 0.0, 0.0])  # a node every 2 m along a straight corridor, heading +x


def corridor_particle(nodes: int) -> Particle:
    particle = Particle(PoseGraph(np.zeros(3)), NodeLabels())
    particle.labels.add_node()
    for j in range(1, nodes):
        extend(particle)
    return particle


def extend(particle: Particle) -> None:
    j = particle.labels.node_count
    particle.pose_graph.add_node(Constraint(j - 1, j, STEP, np.eye(3) * 1e-4))
    particle.labels.add_node()
    particle.add_edge(Edge.between(j - 1, j, "temporal"))


def describe(text: str, node: int) -> QueuedDescription:
    (clause,) = parse(text).clauses
    return QueuedDescription(clause, text, node)


def test_anticipatory_description_waits_until_its_landmark_is_known() -> None:
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    particle = corridor_particle(4)
    particle.queue.append(describe("The lab is past the hallway", node=1))
    assert grounder.retry(particle, current_node=3) == []  # "hallway" never heard
    assert len(particle.queue) == 1
    for _ in range(8):
        extend(particle)
    for node in (4, 5, 6):  # the guide walks into the hallway and says so
        particle.labels.observe(node, vocabulary.index("hallway"), 1.0)
    applied = grounder.retry(particle, current_node=11)
    assert len(applied) == 1 and particle.queue == []
    grounding = applied[0]
    assert grounding.applied_at_node == 11
    likelihoods = grounding.figure_likelihoods
    assert likelihoods.max() >= 0.2
    assert grounding.best_node > 6  # past the hallway, ahead of where it was said
    lab = vocabulary.find("lab")
    evidence = particle.labels.evidence(len(vocabulary))[:, lab]
    assert evidence[grounding.best_node] > 0.2 and evidence[:2].max() < evidence.max() / 2
    assert np.all(evidence[4:7] == 0)  # the hallway itself is not the lab


def test_equal_particles_share_the_grounding_work() -> None:
    vocabulary = Vocabulary()
    grounder = AllocentricGrounder(load_default(), vocabulary)
    first = corridor_particle(10)
    first.labels.observe(3, vocabulary.index("hallway"), 1.0)
    second = first.copy()
    for particle in (first, second):
        particle.queue.append(describe("The gym is down the hall", node=1))
    (a,), (b,) = grounder.retry(first, 9), grounder.retry(second, 9)
    np.testing.assert_array_equal(a.figure_likelihoods, b.figure_likelihoods)
    assert len(grounder._cache) == 1
    # "down the hall" from node 1, the hall at node 3: ahead scores above behind the robot
    assert a.figure_likelihoods[9] > 2 * a.figure_likelihoods[0]


def test_baseline_drops_allocentric_language() -> None:
    particle = corridor_particle(3)
    particle.queue.append(describe("The gym is down the hall", node=1))
    assert NoAllocentricGrounding().retry(particle, 2) == [] and particle.queue == []

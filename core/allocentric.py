"""Allocentric and anticipatory language (paper 4.3, 4.3.1, 6.1): "The gym is down the hall".

A description names a figure by its relation to a landmark. For one particle, the landmark
candidates are the nodes within ``LANDMARK_REACH_M`` of the robot (the guide refers to what
is in view) whose label evidence includes the landmark's label (normalized: we assume the
landmark is in the map); the G³ model scores every figure node (within ``FIGURE_REACH_M``) by the path
from the robot's node (when the words were said) through each landmark, and eq. 19
marginalizes the landmarks. Each node then gains Δα = its figure likelihood.

When no figure reaches ``threshold`` (0.2), or the landmark was never labelled, the
description waits in the particle's queue and is retried whenever the map grows or labels
change; many particles may apply it at different times. Results are cached by topology, so
particles that share a topology (and therefore poses and labels) share the work.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.grounding import GroundingModel
from core.grounding_features import GroundingGraph
from core.labels import Vocabulary
from core.parser import Clause
from core.particles import Particle

MIN_DELTA = 0.05  # figure likelihoods below this are not written into the labels
RELATIVE_FLOOR = 0.5  # ... nor those below this share of the best (keeps the smear local)
HERE_NODES = 1  # nodes either side of the robot's that count as where it stands
LANDMARK_REACH_M = 20.0  # landmarks farther from where the words were said are not meant
FIGURE_REACH_M = 35.0  # nor are figures farther than this


@dataclass(frozen=True)
class QueuedDescription:
    """An allocentric clause waiting to be grounded, with where the robot was when said."""

    clause: Clause
    text: str
    robot_node: int

    def __str__(self) -> str:
        return f"{self.text!r} (said at node {self.robot_node})"


@dataclass(frozen=True)
class Grounding:
    """Where a description landed in one particle: figure likelihood per node."""

    description: QueuedDescription
    figure_likelihoods: np.ndarray
    applied_at_node: int

    @property
    def best_node(self) -> int:
        return int(np.argmax(self.figure_likelihoods))


class AllocentricGrounder:
    """Grounds queued descriptions of every particle, sharing work across equal topologies."""

    def __init__(self, model: GroundingModel, vocabulary: Vocabulary,
                 threshold: float = 0.2) -> None:
        self.model = model
        self.vocabulary = vocabulary
        self.threshold = threshold
        self._cache: dict[tuple, np.ndarray | None] = {}

    def retry(self, particle: Particle, current_node: int) -> list[Grounding]:
        """Try every queued description of the particle; apply and dequeue those that ground."""
        applied, waiting = [], []
        for description in particle.queue:
            likelihoods = self._likelihoods(particle, description)
            if likelihoods is None or likelihoods.max() < self.threshold:
                waiting.append(description)
                continue
            label = self.vocabulary.index(description.clause.figure)
            floor = max(MIN_DELTA, RELATIVE_FLOOR * likelihoods.max())
            deltas = np.where(likelihoods >= floor, likelihoods, 0.0)
            particle.labels.observe_many(label, deltas)
            applied.append(Grounding(description, likelihoods, current_node))
        particle.queue = waiting
        return applied

    def _likelihoods(self, particle: Particle, description: QueuedDescription
                     ) -> np.ndarray | None:
        landmark = self.vocabulary.find(description.clause.landmark or "")
        column = (particle.labels.evidence(len(self.vocabulary))[:, landmark].tobytes()
                  if landmark is not None else b"")
        key = (description, particle.pose_graph.poses().round(4).tobytes(), column,
               particle.topology_key())
        if key not in self._cache:
            self._cache[key] = self._ground(particle, description)
        return self._cache[key]

    def _ground(self, particle: Particle, description: QueuedDescription) -> np.ndarray | None:
        landmark = self.vocabulary.find(description.clause.landmark or "")
        if landmark is None:
            return None  # the landmark's label was never heard: anticipatory
        poses = particle.pose_graph.poses()
        evidence = particle.labels.evidence(len(self.vocabulary))[:, landmark]
        # the guide points at a landmark in view: labelled nodes near the robot's position
        near = np.linalg.norm(poses[:, :2] - poses[description.robot_node, :2], axis=1)
        evidence = np.where(near <= LANDMARK_REACH_M, evidence, 0.0)
        if not evidence.any():
            return None
        distributions = particle.labels.distributions(len(self.vocabulary))[:, landmark]
        p_landmark = np.where(evidence > 0, distributions, 0.0)
        p_landmark = p_landmark / p_landmark.sum()
        graph = GroundingGraph(poses[:, :2], tuple((e.i, e.j) for e in particle.edges),
                               poses[:, 2])
        likelihoods = self.model.figure_likelihoods(description.clause.relation, graph,
                                                    description.robot_node,
                                                    float(poses[description.robot_node, 2]),
                                                    p_landmark)
        # the figure is neither the landmark (nodes surely the landmark cannot be it) nor
        # where the robot stands (that would have been said "this is the ...")
        likelihoods = likelihoods * (1.0 - p_landmark / p_landmark.max())
        here = description.robot_node
        likelihoods[max(here - HERE_NODES, 0): here + HERE_NODES + 1] = 0.0
        # ... and it is a place within sight of where the words were said
        return np.where(near <= FIGURE_REACH_M, likelihoods, 0.0)


class NoAllocentricGrounding:
    """Null grounder (the baseline, paper 5.1.1): allocentric language is not used."""

    def retry(self, particle: Particle, current_node: int) -> list[Grounding]:
        particle.queue = []
        return []

"""Allocentric and anticipatory language (paper 4.3, 4.3.1, 6.1): "The gym is down the hall".

A description names a figure by its relation to a landmark. For one particle, the landmark
candidates are the nodes whose label evidence includes the landmark's label (normalized:
we assume the landmark is in the map); the G³ model scores every figure node by the path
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
            deltas = np.where(likelihoods >= MIN_DELTA, likelihoods, 0.0)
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
        evidence = particle.labels.evidence(len(self.vocabulary))[:, landmark]
        if not evidence.any():
            return None
        distributions = particle.labels.distributions(len(self.vocabulary))[:, landmark]
        p_landmark = np.where(evidence > 0, distributions, 0.0)
        p_landmark = p_landmark / p_landmark.sum()
        poses = particle.pose_graph.poses()
        graph = GroundingGraph(poses[:, :2], tuple((e.i, e.j) for e in particle.edges),
                               poses[:, 2])
        likelihoods = self.model.figure_likelihoods(description.clause.relation, graph,
                                                    description.robot_node,
                                                    float(poses[description.robot_node, 2]),
                                                    p_landmark)
        # the figure is not the landmark: nodes surely the landmark cannot be the figure
        return likelihoods * (1.0 - p_landmark / p_landmark.max())


class NoAllocentricGrounding:
    """Null grounder (the baseline, paper 5.1.1): allocentric language is not used."""

    def retry(self, particle: Particle, current_node: int) -> list[Grounding]:
        particle.queue = []
        return []

"""The mapping engine: Algorithm 1 of the paper, one finished node at a time.

Feed it a tour's messages (``feed``); it builds nodes every ``node_spacing_m`` of travel
and, for each, runs the four steps for every particle, then normalizes the weights and
resamples when N_eff < N/2. ``snapshot()`` freezes the result. Same tour, seed and config
give the identical snapshot.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from core.config import EngineConfig
from core.labels import NodeLabels, Vocabulary
from core.language import Description, LabelGrounder, NoAllocentricGrounding, read_egocentric
from core.loop_closure import (LoopClosureVerifier, Measurement, log_likelihood,
                               temporal_measurement)
from core.nodes import Node, NodeBuilder
from core.particles import (Edge, Particle, effective_sample_size, normalized_weights,
                            systematic_resample)
from core.pose_graph import Constraint, PoseGraph
from core.proposals import (Candidate, distance_probabilities, label_weights, sample_edges,
                            semantic_probabilities, world_position_covariances)
from core.scan_matching import MatcherConfig, ScanMatcher
from core.snapshot import Snapshot, take_snapshot
from core.tour_format import Message, TourHeader

DEFAULT_SPACING_M = 2.0


@dataclass(frozen=True)
class NodeTiming:
    node: int
    latency_ms: float
    loop_closures: int
    resampled: bool


@dataclass(frozen=True)
class UtteranceOutcome:
    node: int
    text: str
    understood: bool
    label: str | None
    reason: str | None


class Engine:
    """A Rao-Blackwellized particle filter over semantic graphs (one tour session)."""

    def __init__(self, header: TourHeader, config: EngineConfig,
                 grounder: LabelGrounder | None = None) -> None:
        self.config = config
        self.spacing_m = config.node_spacing_m or header.node_spacing_m or DEFAULT_SPACING_M
        self.builder = NodeBuilder(header.laser, self.spacing_m, config.local_map_max_range_m)
        self.matcher = ScanMatcher(MatcherConfig(resolution_m=config.matcher.resolution_m,
                                                 sigma_m=config.matcher.sigma_m))
        self.verifier = LoopClosureVerifier(self.matcher, config.matcher,
                                            config.proposals.mahalanobis_gate)
        self.grounder = grounder or NoAllocentricGrounding()
        self.rng = np.random.default_rng(config.seed)
        self.vocabulary = Vocabulary()
        self.nodes: list[Node] = []
        self.particles: list[Particle] = []
        self.timings: list[NodeTiming] = []
        self.utterances: list[UtteranceOutcome] = []

    def feed(self, message: Message) -> list[Node]:
        """Take one message; returns the nodes it completed (already in the map)."""
        finished = list(self.builder.feed(message))
        for node in finished:
            self.add_node(node)
        return finished

    def feed_all(self, messages: Iterable[Message]) -> None:
        for message in messages:
            self.feed(message)
        self.finish()

    def finish(self) -> None:
        """Close the node open at the end of the tour."""
        last = self.builder.finish()
        if last is not None:
            self.add_node(last)

    def add_node(self, node: Node) -> None:
        """Algorithm 1 for one new node, over all particles."""
        started = time.perf_counter()
        self.nodes.append(node)
        descriptions = self._read(node)
        if node.id == 0:
            self._start(node, descriptions)
            self._record(node, started, 0, False)
            return
        temporal = temporal_measurement(self.nodes[-2], node, self.matcher,
                                        self.config.matcher, self.config.odometry)
        proposed = []
        for particle in self.particles:
            # 1. Propose: the new node with its temporal edge and its words, then loop closures
            self._extend(particle, node, temporal, descriptions)
            proposed.append(self._propose(particle, node))
        measurements = _distinct(proposed)
        for particle, own in zip(self.particles, proposed):
            # 4. Weight by the new measurements under the pose distribution before them
            particle.log_weight += sum(log_likelihood(particle.pose_graph, m)
                                       for m in measurements)
            # 2. Update the metric map with the accepted edges
            particle.pose_graph.add_constraints([m.constraint() for m in own])
            # 3. Update the labels: propagation along new edges, then allocentric language
            self._update_labels(particle, node, own, descriptions)
        resampled = self._normalize_and_resample()
        self._record(node, started, len(measurements), resampled)

    def _read(self, node: Node) -> list[Description]:
        descriptions = []
        for utterance in node.utterances:
            description = read_egocentric(utterance.text)
            if description.egocentric:
                self.vocabulary.index(description.label)
            descriptions.append(description)
            self.utterances.append(UtteranceOutcome(node.id, utterance.text,
                                                    description.egocentric,
                                                    description.label, description.reason))
        return descriptions

    def _start(self, node: Node, descriptions: list[Description]) -> None:
        for _ in range(self.config.particles):
            particle = Particle(PoseGraph(np.zeros(3)), NodeLabels(self.config.labels.alpha0))
            particle.labels.add_node()
            self._hear(particle, node, descriptions)
            self.particles.append(particle)

    def _extend(self, particle: Particle, node: Node, temporal: Constraint,
                descriptions: list[Description]) -> None:
        particle.pose_graph.add_node(temporal)
        particle.add_edge(Edge.between(temporal.i, temporal.j, "temporal"))
        particle.labels.add_node()
        particle.labels.propagate(temporal.i, temporal.j, self.config.labels.propagated_delta)
        self._hear(particle, node, descriptions)

    def _hear(self, particle: Particle, node: Node, descriptions: list[Description]) -> None:
        """Egocentric language: Δα = 1 for the current node."""
        for description in descriptions:
            if description.egocentric:
                particle.labels.observe(node.id, self.vocabulary.index(description.label), 1.0)

    def _propose(self, particle: Particle, node: Node) -> list[Measurement]:
        candidates = self._distance_candidates(particle, node)
        if self.config.proposals.semantic:
            candidates += self._semantic_candidates(particle)
        verified = [self.verifier.verify(c, particle.pose_graph, self.nodes) for c in candidates]
        return [m for m in verified if m is not None]

    def _distance_candidates(self, particle: Particle, node: Node) -> list[Candidate]:
        settings = self.config.proposals
        old = node.id - settings.min_node_gap
        if old <= 0:
            return []
        graph = particle.pose_graph
        poses = graph.poses()
        covariances = world_position_covariances(poses, graph.marginal_covariances())
        p = distance_probabilities(poses[node.id, :2], covariances[node.id], poses[:old, :2],
                                   covariances[:old], settings.gamma)
        eligible = np.array([not particle.has_edge(node.id, j) for j in range(old)])
        chosen = sample_edges(p, eligible, settings.distance_samples, self.rng)
        return [Candidate(node.id, int(j), "metric", float(p[j])) for j in chosen]

    def _semantic_candidates(self, particle: Particle) -> list[Candidate]:
        settings = self.config.proposals
        evidence = particle.labels.evidence(len(self.vocabulary))
        if evidence.shape[1] == 0:
            particle.labels.take_changed()
            return []
        weights = label_weights(evidence, settings.frequent_label_penalty)
        informative = evidence.max(axis=1) > 0
        candidates = []
        for i in sorted(particle.labels.take_changed()):
            p = semantic_probabilities(evidence, i, weights)
            far = np.abs(np.arange(len(p)) - i) > settings.min_node_gap
            eligible = informative & far & np.array([not particle.has_edge(i, j)
                                                     for j in range(len(p))])
            for j in sample_edges(p, eligible, settings.semantic_samples, self.rng):
                new, old = max(i, int(j)), min(i, int(j))
                candidates.append(Candidate(new, old, "semantic", float(p[j])))
        return candidates

    def _update_labels(self, particle: Particle, node: Node, own: list[Measurement],
                       descriptions: list[Description]) -> None:
        for measurement in own:
            c = measurement.candidate
            particle.add_edge(Edge.between(c.new, c.old, c.kind))
            particle.labels.propagate(c.new, c.old, self.config.labels.propagated_delta)
        for description in descriptions:
            if not description.egocentric and description.label is not None:
                if not self.grounder.ground(particle, description, node.id):
                    particle.queue.append(description)

    def _normalize_and_resample(self) -> bool:
        weights = normalized_weights(np.array([p.log_weight for p in self.particles]))
        for particle, weight in zip(self.particles, weights):
            particle.log_weight = float(np.log(weight)) if weight > 0 else -np.inf
        if effective_sample_size(weights) >= self.config.resample_threshold * len(weights):
            return False
        keep = systematic_resample(weights, self.rng)
        self.particles = [self.particles[k].copy() for k in keep]
        for particle in self.particles:
            particle.log_weight = 0.0
        return True

    def _record(self, node: Node, started: float, closures: int, resampled: bool) -> None:
        latency_ms = (time.perf_counter() - started) * 1e3
        self.timings.append(NodeTiming(node.id, latency_ms, closures, resampled))

    def snapshot(self, with_covariance: bool = True) -> Snapshot:
        """The particle set frozen now (empty before the first node)."""
        return take_snapshot(self.particles, [n.t for n in self.nodes],
                             self.vocabulary.labels, with_covariance)


def _distinct(proposed: list[list[Measurement]]) -> list[Measurement]:
    """The measurement set z_t: every accepted edge of any particle, best score per pair."""
    best: dict[tuple[int, int], Measurement] = {}
    for measurements in proposed:
        for m in measurements:
            key = (m.candidate.old, m.candidate.new)
            if key not in best or m.score > best[key].score:
                best[key] = m
    return [best[key] for key in sorted(best)]

"""The mapping engine: Algorithm 1 of the paper, one finished node at a time.

Feed it a tour's messages (``feed``); it builds nodes every ``node_spacing_m`` of travel
and, for each, runs the four steps for every particle, then normalizes the weights and
resamples when N_eff < N/2. ``snapshot()`` freezes the result. Same tour, seed and config
give the identical snapshot.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from core.config import EngineConfig
from core.mapping.allocentric import QueuedDescription, grounder_for
from core.mapping.grounding_warmup import warm as warm_grounding
from core.mapping.hearing import Heard, LanguageEvent, hear
from core.mapping.labels import NodeLabels, Vocabulary
from core.mapping.loop_closure import LoopClosureVerifier, Measurement, log_likelihood
from core.mapping.nodes import Node, node_builder
from core.mapping.particles import (
    Edge,
    Particle,
    effective_sample_size,
    mark_shared,
    merge_states,
    normalized_weights,
    split_writers,
    systematic_resample,
)
from core.mapping.pose_graph import Constraint, PoseGraph
from core.mapping.propagation import propagate_edge
from core.mapping.proposals import (
    Candidate,
    distance_probabilities,
    label_weights,
    sample_edges,
    semantic_probabilities,
    world_position_covariances,
)
from core.mapping.random_streams import RandomStreams
from core.mapping.retraction import Retraction, retract
from core.mapping.scan_matching import ScanMatcher
from core.mapping.snapshot import Snapshot, take_snapshot
from core.mapping.stepping import distinct, edge_key, one_per_pair, plan_priors, plan_weights
from core.mapping.temporal import temporal_measurement
from core.threads import single_threaded_blas
from core.tours.format import Message, TourHeader, UtteranceMessage


@dataclass(frozen=True)
class NodeTiming:
    node: int
    latency_ms: float
    loop_closures: int
    resampled: bool


class Engine:
    """A Rao-Blackwellized particle filter over semantic graphs (one tour session)."""

    def __init__(self, header: TourHeader, config: EngineConfig) -> None:
        single_threaded_blas()  # results that do not depend on the core count
        self.config = config
        self.builder = node_builder(header, config)
        self.spacing_m = self.builder.spacing_m
        self.front_end = self.builder.poses
        self.matcher = ScanMatcher(config.matcher)
        self.verifier = LoopClosureVerifier(
            self.matcher, config.matcher, config.proposals.mahalanobis_gate
        )
        self.random = RandomStreams.from_seed(config.seed)  # a stream per use: all modes alike
        self.vocabulary = Vocabulary()
        # allocentric language into the labels in the semantic and labels-only runs
        self.grounder = grounder_for(config, self.vocabulary)
        warm_grounding(config)  # its kernels and the proposals' compiled before node 1
        self.nodes: list[Node] = []
        self.particles: list[Particle] = []
        self.timings: list[NodeTiming] = []
        self.language: list[LanguageEvent] = []
        # per graph state (``PoseGraph.state_key``: one shared graph or copies that agree),
        # this node: distance probabilities, verifications
        self._step_memo: dict[bytes, tuple[PoseGraph, np.ndarray]] = {}
        self._verified: dict[tuple[bytes, Candidate], Measurement | None] = {}

    def feed(self, message: Message) -> list[Node]:
        """Take one message; returns the nodes it completed (already in the map)."""
        due = time.perf_counter()  # a node is due at the scan that ends it: the front end's
        finished = list(self.builder.feed(message))  # work on that scan counts in its latency
        for node in finished:
            self.add_node(node, due)
        return finished

    def finish(self) -> None:
        """Close the node open at the end of the tour."""
        last = self.builder.finish()
        if last is not None:
            self.add_node(last)

    def add_node(
        self, node: Node, due: float | None = None, temporal: Constraint | None = None
    ) -> None:
        """Algorithm 1 for one new node, over all particles; latency counts from ``due``
        (a ``time.perf_counter()`` reading), else from now. ``temporal``: the node's edge to
        the previous one, if already measured (``temporal_measurement``, which depends on
        the two nodes alone: a replay's worker process measures it)."""
        started = time.perf_counter() if due is None else due
        self.nodes.append(node)
        self._step_memo, self._verified = {}, {}
        heard = hear(node, self.vocabulary)
        self.language.extend(heard.events)
        if node.id == 0:
            self._start(node, heard)
            self._record(node, started, 0, False)
            return
        if temporal is None:
            temporal = temporal_measurement(
                self.nodes[-2], node, self.matcher, self.config.matcher, self.config.odometry
            )
        if self.config.share_particle_work:
            merge_states(self.particles)  # one object per graph state: each updated once
        candidates = []
        for particle in self.particles:
            # 1. Propose: the new node with its temporal edge and its words, then loop closures
            self._extend(particle, node, temporal, heard)
            candidates.append(self._propose(particle, node))
        plan_priors(self.particles, candidates)  # before verifying: a graph's groups of priors
        proposed = [self._verified_of(p, own) for p, own in zip(self.particles, candidates)]
        measurements = distinct(proposed)
        plan_weights(self.particles, measurements)  # z_t's priors grouped, per graph state
        weights: dict[bytes, float] = {}  # per graph state: particles in one state agree
        for particle in self.particles:
            # 4. Weight by the new measurements under the pose distribution before them
            graph = particle.pose_graph
            if graph.state_key not in weights:
                weights[graph.state_key] = sum(log_likelihood(graph, m) for m in measurements)
            particle.log_weight += weights[graph.state_key]
        # 2. Update the metric map with the accepted edges, once per distinct graph and edges
        for k in split_writers(self.particles, [edge_key(own) for own in proposed]):
            self.particles[k].pose_graph.add_constraints([m.constraint() for m in proposed[k]])
        for particle, own in zip(self.particles, proposed):
            # 3. Update the labels: propagation along new edges, then allocentric language
            self._update_labels(particle, node, own)
        self._log_groundings(node)
        resampled = self._normalize_and_resample()
        self._record(node, started, len(measurements), resampled)

    def _start(self, node: Node, heard: Heard) -> None:
        for _ in range(self.config.particles):
            particle = Particle(PoseGraph(np.zeros(3)), NodeLabels(self.config.labels.alpha0))
            particle.labels.add_node()
            self._hear(particle, node, heard)
            self.particles.append(particle)

    def _extend(self, particle: Particle, node: Node, temporal: Constraint, heard: Heard) -> None:
        if particle.pose_graph.node_count == temporal.j:  # not yet added via a sharing sibling
            particle.pose_graph.add_node(temporal)
        particle.add_edge(Edge.between(temporal.i, temporal.j, "temporal"))
        particle.labels.add_node()
        propagate_edge(particle, self.nodes, temporal.i, temporal.j, self.config.labels)
        self._hear(particle, node, heard)

    def _hear(self, particle: Particle, node: Node, heard: Heard) -> None:
        """Egocentric language: Δα = 1 for the current node; descriptions join the queue."""
        for label in heard.labels:
            particle.labels.observe(node.id, self.vocabulary.index(label), 1.0)
        particle.queue.extend(heard.descriptions)

    def _propose(self, particle: Particle, node: Node) -> list[Candidate]:
        candidates = self._distance_candidates(particle, node)
        if self.config.proposals.semantic:
            candidates += self._semantic_candidates(particle)
        return one_per_pair(candidates)

    def _verified_of(self, particle: Particle, candidates: list[Candidate]) -> list[Measurement]:
        verified = [self._verify(c, particle.pose_graph) for c in candidates]
        return [m for m in verified if m is not None]

    def _verify(self, candidate: Candidate, graph: PoseGraph) -> Measurement | None:
        """The verifier's answer, once per graph state and candidate at this node (graphs
        do not change while particles propose; those in one state get the same)."""
        key = (graph.state_key, candidate)
        if key not in self._verified:
            self._verified[key] = self.verifier.verify(candidate, graph, self.nodes)
        return self._verified[key]

    def _distance_candidates(self, particle: Particle, node: Node) -> list[Candidate]:
        settings = self.config.proposals
        old = node.id - settings.min_node_gap
        if old <= 0:
            return []
        p = self._distance_probabilities(particle.pose_graph, node, old)
        eligible = particle.unconnected(node.id, old)
        chosen = sample_edges(p, eligible, settings.distance_samples, self.random.distance)
        return [Candidate(node.id, int(j), "metric", float(p[j])) for j in chosen]

    def _distance_probabilities(self, graph: PoseGraph, node: Node, old: int) -> np.ndarray:
        """Eqs. 6-8 for the new node against nodes 0..old-1; once per distinct graph."""
        known = self._step_memo.get(graph.state_key)
        if known is not None:
            graph.adopt_marginals(known[0])  # what asking would have left in its cache
            return known[1]
        settings = self.config.proposals
        poses = graph.poses()
        covariances = world_position_covariances(
            poses, graph.marginal_covariances(settings.marginal_refresh_nodes)
        )
        p = distance_probabilities(
            poses[node.id, :2],
            covariances[node.id],
            poses[:old, :2],
            covariances[:old],
            settings.gamma,
        )
        self._step_memo[graph.state_key] = (graph, p)
        return p

    def _semantic_candidates(self, particle: Particle) -> list[Candidate]:
        settings = self.config.proposals
        changed = particle.labels.take_changed()  # none (most particles, most nodes): no draw
        evidence = particle.labels.evidence(len(self.vocabulary)) if changed else None
        if evidence is None or evidence.shape[1] == 0:
            return []
        weights = label_weights(evidence, settings.frequent_label_penalty)
        informative = evidence.max(axis=1) > 0
        candidates = []
        for i in sorted(changed):
            p = semantic_probabilities(evidence, i, weights)
            far = np.abs(np.arange(len(p)) - i) > settings.min_node_gap
            eligible = informative & far & particle.unconnected(i, len(p))
            for j in sample_edges(p, eligible, settings.semantic_samples, self.random.semantic):
                new, old = max(i, int(j)), min(i, int(j))
                candidates.append(Candidate(new, old, "semantic", float(p[j])))
        # bound the exhaustive searches per step: the likeliest pairs first (paper 5.7)
        candidates.sort(key=lambda c: -c.probability)
        return candidates[: settings.semantic_samples]

    def _update_labels(self, particle: Particle, node: Node, own: list[Measurement]) -> None:
        for measurement in own:
            c = measurement.candidate
            particle.add_edge(Edge.between(c.new, c.old, c.kind))
            propagate_edge(particle, self.nodes, c.new, c.old, self.config.labels)
        particle.groundings.extend(self.grounder.retry(particle, node.id))

    def _log_groundings(self, node: Node) -> None:
        """One event per description that grounded at this node, in however many particles."""
        applied: dict[QueuedDescription, list[int]] = {}
        for particle in self.particles:
            for grounding in particle.groundings:
                if grounding.applied_at_node == node.id:
                    applied.setdefault(grounding.description, []).append(grounding.best_node)
        for description, best in applied.items():
            likeliest = max(set(best), key=best.count)
            detail = (
                f"in {len(best)} of {len(self.particles)} particles; "
                f"likeliest figure node {likeliest}"
            )
            self.language.append(LanguageEvent(node.id, description.text, "grounded", (), detail))

    def _normalize_and_resample(self) -> bool:
        weights = normalized_weights(np.array([p.log_weight for p in self.particles]))
        for particle, weight in zip(self.particles, weights):
            particle.log_weight = float(np.log(weight)) if weight > 0 else -np.inf
        offset = self.random.resampling.random()  # drawn at every node: modes read alike
        if effective_sample_size(weights) >= self.config.resample_threshold * len(weights):
            return False
        keep = systematic_resample(weights, offset)
        share = self.config.share_particle_work
        self.particles = [self.particles[k].copy(share) for k in keep]
        mark_shared(self.particles)
        for particle in self.particles:
            particle.log_weight = 0.0
        return True

    def _record(self, node: Node, started: float, closures: int, resampled: bool) -> None:
        latency_ms = (time.perf_counter() - started) * 1e3
        self.timings.append(NodeTiming(node.id, latency_ms, closures, resampled))

    def retract_utterance(self, utterance: UtteranceMessage) -> Retraction | None:
        """Take back all ``utterance`` (the object fed) did, in every particle (a guide's
        undo: ``core.mapping.retraction``); None if it never reached this engine."""
        return retract(self, utterance)

    def snapshot(self, with_covariance: bool = True) -> Snapshot:
        """The particle set frozen now (empty before the first node)."""
        return take_snapshot(
            self.particles, [n.t for n in self.nodes], self.vocabulary.labels, with_covariance
        )

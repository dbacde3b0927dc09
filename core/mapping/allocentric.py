"""Allocentric and anticipatory language (paper 4.3, 4.3.1, 6.1): "The gym is down the hall".

A description names a figure by its relation to a landmark. For one particle:

- Landmark candidates (eq. 14) are the nodes within ``LANDMARK_REACH_M`` of the robot (when
  the words were said) whose label evidence includes the landmark's label, and the place the
  guide stands in (``path_run``: the run of the path through the robot's node up to where
  it turns), since guides name the hallway they are in ("down the hallway") whether or not
  it was ever labelled. Each is weighted by its label distribution and by
  exp(-distance / ``LANDMARK_SCALE_M``): the guide points at what is in view. A repeated
  description (its figure already named in sight) may describe the way to that place
  through the run the path turns into next (``figure_places.next_run``), a hallway in view.
- The G³ model scores every figure node in sight (within ``FIGURE_REACH_M``) by the path
  from the robot's node through each landmark, and eq. 19 marginalizes the landmarks. The
  figure is neither the landmark nor the place the guide stands in (its run and its whole
  hallway: ``lane``), and (G³'s figure factor) its label's probability there counts,
  relative to the likeliest place that fits the words and the label may name (a named
  instance, else an unnamed place): a place labelled otherwise is a poorer figure than an
  unnamed one, and beside a named instance that fits a new place is the figure only by
  the prior's odds.
- Where the figure may be (``figure_places``): a place named so, or a place first reached
  after the words, never a place named otherwise, nor (for relations pointing ahead) the
  place the robot came through; "near" / "next to" figures are not surely too far from
  the landmark (``TOO_FAR_M``), "at the end of" ones not surely short of the end of the
  way ahead (``short_of_the_end``); and when the likeliest figure lies in a place named
  so, only that place is it. A description of a place never reached stays queued.
- The description waits in the particle's queue, and is retried whenever the map grows or
  labels change, until it is *settled* (``_settled``): the best figure reaches
  ``threshold`` (0.2), the robot has left the place where the words were said, none of
  the newest ``SETTLE_NODES`` fits the words half as well as the best (a place further on
  might fit better), and the place not yet in the map (``figure_places.with_frontier``, a
  virtual node a step past the newest, scored by the same model and rules, its figure prior
  that of an unlabelled node) fits them no better than the best. Anticipatory
  descriptions, of places not yet in the map, therefore wait until the robot has been
  there and gone on. Particles may apply a description at different times.
- Each node then gains Δα = its figure likelihood (eq. 19), where that is within
  ``RELATIVE_FLOOR`` of the best and above ``MIN_DELTA``, capped by the posterior that it
  lies in the figure's place (``place_posterior``: one place, one unit of belief shared with
  the frontier): a description that fits a whole hallway writes a place's worth over it.

Results are cached by graph state (``state_key``), edges, every node's evidence (all of it:
the figure prior's denominator Σα sums every column, so equal totals are not equal floats)
and the labels heard: particles that share them share the work. A retry scores only what
could settle: not one said fewer than ``SETTLE_NODES`` ago, nor one whose robot still
stands where it was said, nor one whose every node the rules above rule out, nor one whose
few nodes left surely do not settle it (``settle_bound``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from core.config import EngineConfig
from core.language.grounding import (
    LANDMARK_SCALE_M,
    GroundingModel,
    canonical_relation,
    load_default,
)
from core.language.grounding_graph import (
    GroundingGraph,
    lane,
    path_run,
    shortest_path_tree,
    step_headings,
    within,
)
from core.language.relation_geometry import TOO_FAR_M
from core.mapping.descriptions import MIN_DELTA, RELATIVE_FLOOR, Grounding, QueuedDescription
from core.mapping.figure_places import (
    NAMED_PLACE_M,
    figure_candidates,
    figure_places,
    fold_copies,
    heard_by,
    label_probabilities,
    next_run,
    place_posterior,
    short_of_the_end,
    via_frontier,
    with_frontier,
)
from core.mapping.labels import Vocabulary
from core.mapping.particles import Particle
from core.mapping.recent_memo import RecentMemo
from core.mapping.settle_bound import Settling, surely_unsettled, warm

HERE_NODES = 1  # nodes either side of the robot's that count as where it stands
LANDMARK_REACH_M = 20.0  # landmarks farther from where the words were said are not meant
FIGURE_REACH_M = 60.0  # nor are figures farther than this
SETTLE_NODES = 3  # a likeliest figure among the newest nodes may still be bettered: wait


@dataclass(frozen=True)
class _Fit:
    """One description in one particle: figure likelihoods (n,), the place (n,) bool the guide
    stood in (``lane``), the frontier's likelihood (``with_frontier``); the posterior on demand."""

    likelihoods: np.ndarray
    place: np.ndarray
    frontier: float
    xy: np.ndarray  # (n, 2) the node positions the likelihoods are of

    @cached_property
    def posterior(self) -> np.ndarray:
        """``place_posterior`` of the likelihoods and the frontier."""
        return place_posterior(self.xy, self.likelihoods, self.frontier)


class AllocentricGrounder:
    """Grounds queued descriptions of every particle, sharing work across equal topologies."""

    def __init__(
        self, model: GroundingModel, vocabulary: Vocabulary, threshold: float = 0.2
    ) -> None:
        self.model = model
        self.vocabulary = vocabulary
        self.threshold = threshold
        self._cache: dict[tuple, _Fit | None] = RecentMemo()  # bounded: keys change per node
        warm(model)  # the bound's compiled pass, ready before the first node (settle_bound)

    def retry(self, particle: Particle, current_node: int) -> list[Grounding]:
        """Try every queued description of the particle; apply and dequeue those that ground.
        What surely cannot settle at this node is not scored (``_fit``)."""
        applied, waiting = [], []
        for description in particle.queue:
            fit = self._fit(particle, description, settling=current_node)
            if fit is None or not self._settled(fit, description, current_node):
                waiting.append(description)
                continue
            grounding = Grounding(description, fit.likelihoods, current_node, fit.posterior)
            particle.labels.observe_many(
                self.vocabulary.index(description.clause.figure), grounding.deltas()
            )
            applied.append(grounding)
        particle.queue = waiting
        return applied

    def _settled(self, fit: _Fit, description: QueuedDescription, current_node: int) -> bool:
        """A grounding is kept once it is confident (``threshold``) and the map has grown
        past it: the robot left the place where the words were said and went on at least
        ``SETTLE_NODES``, none of the newest ``SETTLE_NODES`` fits the words half as well as
        the best, and a place not yet in the map would not fit them better (one ahead might)."""
        best = fit.likelihoods.max()
        newest = fit.likelihoods[current_node - SETTLE_NODES + 1 :]
        return (
            best >= self.threshold
            and not fit.place[current_node]
            and current_node - description.robot_node >= SETTLE_NODES
            and newest.max() < RELATIVE_FLOOR * best
            and fit.frontier <= best
        )

    def _fit(
        self, particle: Particle, description: QueuedDescription, settling: int | None = None
    ) -> _Fit | None:
        """The description's fit in the particle, memoised (module text). With ``settling``
        (the current node), None where it surely cannot settle there: said fewer than
        ``SETTLE_NODES`` nodes before it (``_settled``), or as ``_ground`` finds."""
        if settling is not None and settling - description.robot_node < SETTLE_NODES:
            return None
        evidence = particle.labels.evidence(len(self.vocabulary))
        key = (
            description,
            particle.pose_graph.state_key,  # equal keys: the same poses, to the last bit
            evidence.tobytes(),  # all of it: Σα, p(label)'s denominator, sums every column
            particle.labels.direct_labels(),
            particle.edge_pairs(),  # in order: the order of the grounding graph's edges
            settling,
        )
        try:  # one look-up on a hit: hashing the key walks every edge and node
            return self._cache[key]
        except KeyError:
            fit = self._cache[key] = self._ground(particle, description, evidence, settling)
            return fit

    def _ground(
        self,
        particle: Particle,
        description: QueuedDescription,
        evidence: np.ndarray,
        settling: int | None = None,
    ) -> _Fit | None:
        """The fit; with ``settling``, None without scoring where it could not settle at that
        node: the robot still stands where the words were said, or every node is ruled out
        as the figure by the rules below that do not depend on the scores (all would be 0)."""
        relation = description.clause.relation
        if relation is None:  # only allocentric clauses queue, and they all have one
            return None
        size = len(self.vocabulary)
        n = particle.pose_graph.node_count
        # the last node is the frontier, a place not yet in the map (``with_frontier``)
        poses, edges = with_frontier(particle.pose_graph.poses(), particle.edge_pairs())
        near = np.linalg.norm(poses[:, :2] - poses[description.robot_node, :2], axis=1)
        landmark = self.vocabulary.find(description.clause.landmark or "")
        # the place the guide stands in: its run of the path (also a landmark candidate) and,
        # where the figure may not be, its hallway, but not a place named as the figure
        # along that hallway ("the lobby is at the end of the hallway")
        xy, said = poses[:, :2], description.robot_node
        figure = self.vocabulary.find(description.clause.figure)
        spoken, named = heard_by(particle.labels, figure)  # a label; the figure's label
        headings = step_headings(xy)  # shared by the runs of the path asked for below
        run = path_run(xy, said, headings=headings)
        here = run | (lane(xy, said, run=run) & ~within(xy, named, NAMED_PLACE_M))
        if settling is not None and here[settling]:
            return None
        labelled = np.zeros(len(poses), dtype=bool)
        if landmark is not None:
            labelled[:n] = evidence[:, landmark] > 0
        in_sight = near <= FIGURE_REACH_M  # figures are within sight of the words
        candidates = (labelled & (near <= LANDMARK_REACH_M)) | run
        if (named & in_sight).any():
            # a place named so in sight: the words may describe the way to it, through the
            # hallway the path turns into next
            candidates |= next_run(xy, run, near <= LANDMARK_REACH_M, headings)
        candidates[n] = False  # the frontier is a figure hypothesis, never a landmark
        p_landmark_label, p_label = label_probabilities(particle.labels, (landmark, figure), size)
        p_landmark = np.where(candidates, p_landmark_label * np.exp(-near / LANDMARK_SCALE_M), 0.0)
        if not p_landmark.any():
            return None
        p_landmark = p_landmark / p_landmark.sum()
        unlike = 1.0 - p_landmark / p_landmark.max()
        too_far = TOO_FAR_M.get(canonical_relation(relation))
        close = None if too_far is None else within(xy, p_landmark > 0, too_far)
        end = canonical_relation(relation) == "at the end of"
        short = short_of_the_end(xy, said, float(poses[said, 2])) if end else None
        around = slice(max(said - HERE_NODES, 0), said + HERE_NODES + 1)
        places = figure_places(xy, spoken, named, said, run, relation, headings)
        left = figure_candidates((unlike != 0) & ~here & in_sight & places, around, close, short)
        if settling is not None and not left.any():
            return None
        graph = GroundingGraph(poses[:, :2], edges, poses[:, 2])
        # a named instance in sight that the map's paths do not reach yet may be the figure
        # the way ahead leads to: score it through the frontier too (``via_frontier``)
        unreached = named & in_sight
        if unreached.any():
            unreached &= shortest_path_tree(graph, said).dist_m > FIGURE_REACH_M
        graph, copies = via_frontier(graph, unreached)
        p_landmark = np.concatenate([p_landmark, np.zeros(len(copies))])
        if settling is not None:  # surely not settling here? its few nodes scored (settle_bound)
            bound = Settling(self.threshold, settling - SETTLE_NODES + 1, n, named)
            args = (relation, graph, (said, float(poses[said, 2])), p_landmark, copies, left)
            if surely_unsettled(self.model, *args, (unlike, p_label), bound):
                return None
        likelihoods = self.model.figure_likelihoods(
            relation, graph, said, float(poses[said, 2]), p_landmark
        )
        likelihoods = fold_copies(likelihoods, copies)
        # the figure is neither the landmark (nodes surely the landmark cannot be it) nor
        # where the robot stands (that would have been said "this is the ...")
        likelihoods = likelihoods * unlike * ~here
        likelihoods[around] = 0.0
        # ... and it is a place within sight of where the words were said
        likelihoods = np.where(in_sight, likelihoods, 0.0)
        likelihoods = likelihoods * places
        # ... and not surely too far from every landmark candidate for "near" / "next to"
        if close is not None:
            likelihoods = np.where(close, likelihoods, 0.0)
        # ... nor, "at the end of", surely short of the end of the way ahead
        if short is not None:
            likelihoods *= ~short
        # G³'s figure factor, relative to the likeliest place that fits and the label may
        # name (a named instance, else an unnamed place: the frontier's prior; module text)
        if likelihoods.any():
            fits = np.where(likelihoods >= MIN_DELTA, p_label, 0.0)[:n]
            reference = max(fits.max(), p_label[n])
            likelihoods = likelihoods * np.where(likelihoods > 0, p_label, 0.0) / reference
            # a named instance is one place: when the likeliest figure in the map lies in a
            # place named so, the description is about that place, not also about others
            # that fit (the frontier, a place not yet seen, still competes with it)
            best = np.zeros(len(poses), dtype=bool)
            best[np.argmax(likelihoods[:n])] = True
            instance = named & within(xy, best, NAMED_PLACE_M)
            if instance.any():
                keep = within(xy, instance, NAMED_PLACE_M)
                keep[n] = True
                likelihoods = np.where(keep, likelihoods, 0.0)
        return _Fit(likelihoods[:n], here[:n], float(likelihoods[n]), xy[:n])


class NoAllocentricGrounding:
    """Null grounder (the baseline, paper 5.1.1): allocentric language is not used."""

    def retry(self, particle: Particle, current_node: int) -> list[Grounding]:
        particle.queue = []
        return []


def grounder_for(
    config: EngineConfig, vocabulary: Vocabulary
) -> AllocentricGrounder | NoAllocentricGrounding:
    """The grounder a run's config asks for: allocentric language into the labels in the
    semantic and labels-only runs (``config.allocentric_labels``), none in the baseline."""
    if not config.allocentric_labels:
        return NoAllocentricGrounding()
    return AllocentricGrounder(load_default(), vocabulary, config.labels.anticipatory_threshold)

"""Undoing an utterance: what it did to every particle, taken back (a guide's "undo").

An utterance acts on a particle in the ways ``core.mapping.hearing`` and the engine give it:

- each egocentric clause adds Δα = 1 to its label at the node that heard it, and marks the
  label heard directly there, so edges later added at that node propagated Δα = 0.5 of it
  to their other ends (by default only those in the place it names,
  ``core.mapping.propagation``; every end with the paper's rule); the labels record every
  such flow (``NodeLabels.carried``);
- each allocentric clause joins the particle's anticipatory queue and, once grounded, adds
  every node's Δα (``Grounding.deltas``) to the figure's label.

``retract`` takes each of these back in every particle and drops the utterance from its
node (or from the node still being built, where it has done nothing yet). What it leaves:
edges the labels led to (semantic loop closures stay in the topology and the pose graph),
other descriptions grounded while the labels were there, flows of the same label from other
nodes that heard it, which the undone node's place let through, and the vocabulary
(append-only).
Counts that return to within ``RESIDUE`` of zero are set to exactly zero, so a node the
words alone made informative is uniform again.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from core.language.parser import parse
from core.mapping.allocentric import QueuedDescription
from core.mapping.labels import Vocabulary
from core.mapping.particles import Particle
from core.tours.format import UtteranceMessage

if TYPE_CHECKING:
    from core.mapping.engine import Engine

RESIDUE = 1e-9  # Dirichlet counts this close to zero after a retraction are zero


@dataclass(frozen=True)
class Retraction:
    """What undoing one utterance took back: where it was heard (None: its node was still
    open, so it had done nothing yet), its egocentric labels, and per particle how many of
    its descriptions were still queued and how many had grounded (summed over particles)."""

    text: str
    node: int | None
    labels: tuple[str, ...] = ()
    queued: int = 0
    grounded: int = 0


def retract(engine: Engine, utterance: UtteranceMessage) -> Retraction | None:
    """Take ``utterance`` (the very object fed) out of the engine; None if it never reached
    it. Every particle loses the utterance's Δα, its queued descriptions and its groundings."""
    if engine.builder.drop_unheard(utterance):  # still in the node being built
        return Retraction(utterance.text, None)
    node = _node_of(engine, utterance)
    if node is None:
        return None
    kept = tuple(u for u in engine.nodes[node].utterances if u is not utterance)
    engine.nodes[node] = dataclasses.replace(engine.nodes[node], utterances=kept)
    labels, descriptions = _clauses(utterance.text, node)
    still_direct = {label for u in kept for label in _clauses(u.text, node)[0]}
    queued, grounded = 0, 0
    for particle in engine.particles:
        _retract_labels(particle, engine.vocabulary, node, labels, still_direct)
        q, g = _retract_descriptions(particle, engine.vocabulary, descriptions)
        queued, grounded = queued + q, grounded + g
    return Retraction(utterance.text, node, labels, queued, grounded)


def _node_of(engine: Engine, utterance: UtteranceMessage) -> int | None:
    for node in reversed(engine.nodes):
        if any(u is utterance for u in node.utterances):
            return node.id
    return None


def _clauses(text: str, node: int) -> tuple[tuple[str, ...], tuple[QueuedDescription, ...]]:
    """The egocentric labels and the queued descriptions ``hear`` made of ``text``."""
    result = parse(text)
    if not result.understood:
        return (), ()
    labels = tuple(c.figure for c in result.clauses if c.kind == "egocentric")
    descriptions = tuple(
        QueuedDescription(c, text, node) for c in result.clauses if c.kind != "egocentric"
    )
    return labels, descriptions


def _retract_labels(
    particle: Particle,
    vocabulary: Vocabulary,
    node: int,
    labels: tuple[str, ...],
    still_direct: set[str],
) -> None:
    """Δα = 1 per egocentric clause off the node; a label no longer heard directly there
    also takes back what it propagated (the flows the labels recorded)."""
    for label in labels:
        k = vocabulary.index(label)
        particle.labels.observe(node, k, -1.0, direct=False)
        _zero_residue(particle, vocabulary, k)
    for label in set(labels) - still_direct:
        k = vocabulary.index(label)
        for other, delta in particle.labels.carried(node, k):
            particle.labels.observe(other, k, -delta, direct=False)
        particle.labels.forget_direct(node, k)
        _zero_residue(particle, vocabulary, k)


def _retract_descriptions(
    particle: Particle, vocabulary: Vocabulary, descriptions: tuple[QueuedDescription, ...]
) -> tuple[int, int]:
    """Dequeue each description, or subtract its grounding's Δα; (dequeued, ungrounded)."""
    queued = grounded = 0
    for description in descriptions:
        if description in particle.queue:
            particle.queue.remove(description)
            queued += 1
            continue
        for k, grounding in enumerate(particle.groundings):
            if grounding.description == description:
                figure = vocabulary.index(description.clause.figure)
                particle.labels.observe_many(figure, -grounding.deltas())
                _zero_residue(particle, vocabulary, figure)
                del particle.groundings[k]
                grounded += 1
                break
    return queued, grounded


def _zero_residue(particle: Particle, vocabulary: Vocabulary, label: int) -> None:
    """Counts of ``label`` within ``RESIDUE`` of zero become exactly zero (x - x == 0)."""
    column = particle.labels.evidence(len(vocabulary))[:, label]
    residue = np.where(np.abs(column) < RESIDUE, column, 0.0)
    if residue.any():
        particle.labels.observe_many(label, -residue)

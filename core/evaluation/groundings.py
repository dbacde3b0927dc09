"""What the top particle made of each allocentric description, checked against the truth.

A report has one entry per description, applied ones first (in the order they were
applied), then those still waiting: where it was said, when and where it was applied
and, when the tour carries ground truth, the region the guide meant, whether the
likeliest figure node lies in it and how much of the label update went there. It goes
into ``replay --out`` as ``groundings``; its counts (``grounding_summary``) are the
``allocentric`` metric.
"""

from __future__ import annotations

from typing import Required, TypedDict

import numpy as np

from core.evaluation.ground_truth import GroundTruth
from core.mapping.allocentric import Grounding, QueuedDescription
from core.mapping.engine import Engine
from core.mapping.snapshot import Snapshot
from core.tours.format import UtteranceMeaning


class GroundingEntry(TypedDict, total=False):
    """One description; the keys after ``applied_at_node`` appear only when they apply."""

    text: Required[str]
    said_at_node: Required[int]
    applied_at_node: Required[int | None]  # None: still waiting in the queue
    # once applied
    likeliest_figure_node: int
    likelihood: float
    total_delta: float  # Δα written into the figure's label, over all nodes
    figure_region: str | None  # the true region of that node (None without poses)
    figure_region_label: str | None
    # with the utterance's meaning and true poses
    meant_region: str
    anticipatory: bool
    meant_region_first_node: int | None  # None: the robot never got there
    # both
    correct: bool
    share_in_meant_region: float  # of the Δα written into the figure's label
    early: bool  # applied before the robot first reached the meant region (or it never did)


class GroundingSummary(TypedDict, total=False):
    """Counts over the entries that carry a meaning."""

    descriptions: Required[int]
    applied: Required[int]
    correct: Required[int]
    anticipatory: Required[int]
    anticipatory_applied_after_visit: Required[int]
    applied_early: Required[int]  # applied before the meant region had a node
    never_visited: Required[int]  # descriptions of a region the robot never reached
    never_visited_delta: Required[float]  # total Δα those wrote (0: all left queued)
    mean_share_in_meant_region: float  # only when some were applied


def grounding_report(
    engine: Engine, snapshot: Snapshot, truth: GroundTruth
) -> list[GroundingEntry]:
    """Every allocentric description of the top particle: applied ones, then waiting ones."""
    particle = engine.particles[snapshot.top_particle]
    report = [_entry(engine, truth, g.description, g) for g in particle.groundings]
    return report + [_entry(engine, truth, d, None) for d in particle.queue]


def _entry(
    engine: Engine, truth: GroundTruth, description: QueuedDescription, grounding: Grounding | None
) -> GroundingEntry:
    entry: GroundingEntry = {
        "text": description.text,
        "said_at_node": description.robot_node,
        "applied_at_node": None if grounding is None else grounding.applied_at_node,
    }
    if grounding is not None:
        _add_application(entry, truth, grounding)
    meaning = _meaning(engine, description)
    if meaning is not None and truth.has_poses:
        _add_meaning(entry, truth, meaning, grounding)
    return entry


def _add_application(entry: GroundingEntry, truth: GroundTruth, grounding: Grounding) -> None:
    """The likeliest figure node, its likelihood and (with true poses) its true region."""
    best = grounding.best_node
    region = truth.node_regions[best] if truth.has_poses else None
    entry["likeliest_figure_node"] = best
    entry["likelihood"] = float(grounding.figure_likelihoods[best])
    entry["total_delta"] = float(grounding.deltas().sum())
    entry["figure_region"] = None if region is None else region.id
    entry["figure_region_label"] = None if region is None else region.label


def _add_meaning(
    entry: GroundingEntry,
    truth: GroundTruth,
    meaning: UtteranceMeaning,
    grounding: Grounding | None,
) -> None:
    """The meant region, when the robot first reached it and, once applied, how well."""
    in_meant = np.array(
        [r is not None and r.id == meaning.figure_region for r in truth.node_regions]
    )
    entry["meant_region"] = meaning.figure_region
    entry["anticipatory"] = meaning.anticipatory
    entry["meant_region_first_node"] = int(np.argmax(in_meant)) if in_meant.any() else None
    if grounding is not None:
        deltas = grounding.deltas()
        entry["correct"] = entry["figure_region"] == meaning.figure_region
        entry["share_in_meant_region"] = float(
            deltas[in_meant[: len(deltas)]].sum() / max(deltas.sum(), 1e-12)
        )
        first = entry["meant_region_first_node"]
        entry["early"] = first is None or grounding.applied_at_node < first


def _meaning(engine: Engine, description: QueuedDescription) -> UtteranceMeaning | None:
    """What the guide meant by the description: the meaning of the utterance it came from."""
    return next(
        (
            u.meaning
            for u in engine.nodes[description.robot_node].utterances
            if u.text == description.text and u.meaning is not None
        ),
        None,
    )


def grounding_summary(report: list[GroundingEntry]) -> GroundingSummary:
    """Counts over a report's entries with meanings: applied, likeliest node in the meant
    region, for anticipatory ones applied only once the meant region had a node, applied
    before that, and the descriptions of regions never reached with the Δα they wrote."""
    meant = [e for e in report if "meant_region" in e]
    applied = [e for e in meant if e["applied_at_node"] is not None]
    anticipatory = [e for e in meant if e["anticipatory"]]
    unvisited = [e for e in meant if e["meant_region_first_node"] is None]
    summary: GroundingSummary = {
        "descriptions": len(meant),
        "applied": len(applied),
        "correct": sum(e["correct"] for e in applied),
        "anticipatory": len(anticipatory),
        "anticipatory_applied_after_visit": sum(_applied_after_visit(e) for e in anticipatory),
        "applied_early": sum(e["early"] for e in applied),
        "never_visited": len(unvisited),
        "never_visited_delta": float(sum(e.get("total_delta", 0.0) for e in unvisited)),
    }
    if applied:
        summary["mean_share_in_meant_region"] = float(
            np.mean([e["share_in_meant_region"] for e in applied])
        )
    return summary


def _applied_after_visit(entry: GroundingEntry) -> bool:
    applied, first = entry["applied_at_node"], entry["meant_region_first_node"]
    return applied is not None and first is not None and applied >= first

"""Replaying a tour file through the engine, and what a replay reports.

``replay`` streams the tour into an ``Engine`` (optionally reporting progress), then
freezes the snapshot and computes the metrics the tour's ground truth allows. The result
serializes to the ``replay --out`` JSON: tour, mode, config, snapshot, timing, metrics,
language events and groundings; ``summary()`` is the text ``semantic-maps replay`` prints.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from core.config import EngineConfig
from core.evaluation.ground_truth import GroundTruth, TruthRecorder
from core.evaluation.metrics import (
    ate_rmse,
    mean_path_lengths,
    relation_error,
    semantic_accuracy,
    topology_mass,
)
from core.mapping.allocentric import Grounding, QueuedDescription
from core.mapping.engine import Engine
from core.mapping.snapshot import Snapshot
from core.se2 import compose
from core.tours.io import TourReader, count_messages

Progress = Callable[[float], None]


@dataclass(frozen=True)
class ReplayResult:
    tour: str
    config: EngineConfig
    engine: Engine
    snapshot: Snapshot
    truth: GroundTruth
    metrics: dict

    def latency_ms(self) -> dict[str, float]:
        """Per-node processing time: mean and percentiles (ms)."""
        values = np.array([t.latency_ms for t in self.engine.timings])
        if not len(values):
            return {}
        return {
            "mean": float(values.mean()),
            "std": float(values.std()),
            "p50": float(np.percentile(values, 50)),
            "p95": float(np.percentile(values, 95)),
            "p99": float(np.percentile(values, 99)),
            "max": float(values.max()),
        }

    @cached_property
    def groundings(self) -> list[dict]:
        """``grounding_report`` of this result (computed once)."""
        return grounding_report(self.engine, self.snapshot, self.truth)

    def summary(self) -> str:
        """What ``semantic-maps replay`` prints: map size, loop closures, timing, metrics,
        and a line per allocentric description of the top particle (``describe``)."""
        top = self.snapshot.top
        kinds = {kind: sum(e.kind == kind for e in top.edges) for kind in ("metric", "semantic")}
        lines = [
            f"{self.tour} ({self.config.mode}, {self.config.particles} particles, "
            f"seed {self.config.seed}): {len(top.nodes)} nodes, top particle "
            f"{top.index} (weight {top.weight:.2f}), loop closures: "
            f"{kinds['metric']} metric, {kinds['semantic']} semantic",
            f"topologies: {len(self.snapshot.topology_groups)}, heaviest holds "
            f"{self.snapshot.topology_groups[0].mass:.2f}"
            if top.nodes
            else "no nodes",
            "node latency ms: " + ", ".join(f"{k} {v:.1f}" for k, v in self.latency_ms().items()),
        ]
        for name, value in self.metrics.items():
            if isinstance(value, dict):
                value = ", ".join(f"{k} {v:.3g}" for k, v in value.items()) or "none"
            else:
                value = f"{value:.3f}"
            lines.append(f"{name}: {value}")
        return "\n".join(lines + ["  " + describe(entry) for entry in self.groundings])

    def to_dict(self) -> dict:
        return {
            "tour": self.tour,
            "mode": self.config.mode,
            "config": self.config.model_dump(),
            "snapshot": self.snapshot.to_dict(),
            "timing": {
                "node_latency_ms": self.latency_ms(),
                "nodes": len(self.engine.nodes),
                "scan_matches": self.engine.verifier.matches_run,
            },
            "metrics": self.metrics,
            "language": [vars(event) for event in self.engine.language],
            "groundings": self.groundings,
        }


def replay(
    path: str | Path,
    config: EngineConfig,
    progress: Progress | None = None,
    name: str | None = None,
) -> ReplayResult:
    """Run a whole tour through a fresh engine; ``progress`` gets the fraction of time done."""
    recorder = TruthRecorder()
    with TourReader(path) as reader:
        engine = Engine(reader.header, config)
        for message in _with_progress(reader, path, progress):
            engine.feed(message)
            recorder.feed(message)
        engine.finish()
        header = reader.header
    snapshot = engine.snapshot()
    truth = recorder.ground_truth(header, engine.nodes, 2 * config.local_map_max_range_m)
    metrics = evaluate(engine, snapshot, truth)
    return ReplayResult(name or Path(path).name, config, engine, snapshot, truth, metrics)


def _with_progress(reader: TourReader, path: str | Path, progress: Progress | None):
    if progress is None:
        yield from reader
        return
    total = max(count_messages(path), 1)
    for k, message in enumerate(reader):
        if k % 500 == 0:
            progress(k / total)
        yield message
    progress(1.0)


def evaluate(engine: Engine, snapshot: Snapshot, truth: GroundTruth) -> dict:
    """The metrics of DESIGN.md that this tour's ground truth supports."""
    top = snapshot.top
    gap = engine.config.proposals.min_node_gap
    metrics: dict = {}
    if truth.has_poses and len(top.nodes) > 2:
        path_length, true_length = mean_path_lengths(top, truth, gap)
        metrics |= {
            "topology_mass": topology_mass(snapshot, truth, gap),
            "ate_rmse_m": ate_rmse(top.poses()[:, :2], truth.node_xy),
            "semantic_accuracy": semantic_accuracy(top, truth, snapshot.vocabulary),
            "mean_path_length_m": path_length,
            "true_mean_path_length_m": true_length,
        }
        summary = grounding_summary(grounding_report(engine, snapshot, truth))
        if summary["descriptions"]:
            metrics["allocentric"] = summary
    if truth.relations:
        metrics["relation_error"] = relation_error(
            robot_poses(engine, top.poses()), list(truth.relations)
        )
    return metrics


def robot_poses(engine: Engine, T_world_nodes: np.ndarray) -> dict[float, np.ndarray]:
    """The robot's pose at every scan time, from its node's estimated pose."""
    poses: dict[float, np.ndarray] = {}
    for node, T_world_node in zip(engine.nodes, T_world_nodes):
        for t, T_node_scan in zip(node.scan_t, node.T_node_scans):
            poses[t] = compose(T_world_node, T_node_scan)
    return poses


def grounding_report(engine: Engine, snapshot: Snapshot, truth: GroundTruth) -> list[dict]:
    """What the top particle made of each allocentric description: when it was said and
    applied (None while it still waits), its likeliest figure node and, with ground truth,
    that node's true region beside the region the guide meant (``meaning``), the share of
    the Δα written into the meant region, and the first node in that region."""
    particle = engine.particles[snapshot.top_particle]
    report = [_grounding_entry(engine, truth, g.description, g) for g in particle.groundings]
    return report + [_grounding_entry(engine, truth, d, None) for d in particle.queue]


def _grounding_entry(
    engine: Engine, truth: GroundTruth, description: QueuedDescription, grounding: Grounding | None
) -> dict:
    entry: dict = {
        "text": description.text,
        "said_at_node": description.robot_node,
        "applied_at_node": None if grounding is None else grounding.applied_at_node,
    }
    if grounding is not None:
        best = grounding.best_node
        region = truth.node_regions[best] if truth.has_poses else None
        entry |= {
            "likeliest_figure_node": best,
            "likelihood": float(grounding.figure_likelihoods[best]),
            "figure_region": None if region is None else region.id,
            "figure_region_label": None if region is None else region.label,
        }
    meaning = next(
        (
            u.meaning
            for u in engine.nodes[description.robot_node].utterances
            if u.text == description.text and u.meaning is not None
        ),
        None,
    )
    if meaning is None or not truth.has_poses:
        return entry
    in_meant = np.array(
        [r is not None and r.id == meaning.figure_region for r in truth.node_regions]
    )
    entry |= {
        "meant_region": meaning.figure_region,
        "anticipatory": meaning.anticipatory,
        "meant_region_first_node": int(np.argmax(in_meant)) if in_meant.any() else None,
    }
    if grounding is not None:
        deltas = grounding.deltas()
        entry |= {
            "correct": entry["figure_region"] == meaning.figure_region,
            "share_in_meant_region": float(
                deltas[in_meant[: len(deltas)]].sum() / max(deltas.sum(), 1e-12)
            ),
        }
    return entry


def describe(entry: dict) -> str:
    """One ``grounding_report`` entry in words: when said and applied, and where."""
    line = f"{entry['text']!r} said at node {entry['said_at_node']}: "
    if entry["applied_at_node"] is None:
        line += "still waiting"
    else:
        line += (
            f"applied at node {entry['applied_at_node']}, likeliest figure node "
            f"{entry['likeliest_figure_node']} (region {entry['figure_region']})"
        )
    if "meant_region" in entry:
        first = entry["meant_region_first_node"]
        line += (
            f"; meant {entry['meant_region']}, first reached at node "
            f"{'never' if first is None else first}"
        )
        if "share_in_meant_region" in entry:
            line += f", {entry['share_in_meant_region']:.0%} of the update there"
    return line


def grounding_summary(report: list[dict]) -> dict:
    """Counts over a ``grounding_report`` with meanings: applied, likeliest node in the meant
    region, and for anticipatory ones, applied only once the meant region had a node."""
    meant = [e for e in report if "meant_region" in e]
    applied = [e for e in meant if e["applied_at_node"] is not None]
    anticipatory = [e for e in meant if e["anticipatory"]]
    summary = {
        "descriptions": len(meant),
        "applied": len(applied),
        "correct": sum(e["correct"] for e in applied),
        "anticipatory": len(anticipatory),
        "anticipatory_applied_after_visit": sum(
            e["applied_at_node"] is not None
            and e["meant_region_first_node"] is not None
            and e["applied_at_node"] >= e["meant_region_first_node"]
            for e in anticipatory
        ),
    }
    if applied:
        summary["mean_share_in_meant_region"] = float(
            np.mean([e["share_in_meant_region"] for e in applied])
        )
    return summary

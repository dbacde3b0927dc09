"""Replaying a tour file through the engine, and what a replay reports.

``replay`` streams the tour into an ``Engine`` (optionally reporting progress), then
freezes the snapshot and computes the metrics the tour's ground truth allows. The result
serializes to the ``replay --out`` JSON: tour, mode, config, snapshot, timing, metrics,
language events and groundings (``core.evaluation.groundings``). The CLI turns a result
into text (``app.cli.replay``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from core.config import EngineConfig
from core.evaluation.ground_truth import GroundTruth, TruthRecorder
from core.evaluation.groundings import GroundingEntry, grounding_report, grounding_summary
from core.evaluation.loop_checks import loop_closure_check
from core.evaluation.metrics import (
    mean_path_lengths,
    reference_ate_rmse,
    relation_error,
    semantic_accuracy,
    topology_mass,
)
from core.evaluation.node_stream import can_fork, tour_nodes
from core.evaluation.regions import region_accuracy, region_scores
from core.mapping.engine import Engine
from core.mapping.snapshot import Snapshot
from core.se2 import compose
from core.tours.io import TourReader

Progress = Callable[[float], None]


@dataclass(frozen=True)
class ReplayResult:
    """One replayed tour: the engine at the end, its snapshot, the ground truth, metrics."""

    tour: str
    config: EngineConfig
    engine: Engine
    snapshot: Snapshot
    truth: GroundTruth
    metrics: dict
    node_worker: bool = False  # whether the nodes were built in a worker process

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
    def groundings(self) -> list[GroundingEntry]:
        """``grounding_report`` of this result (computed once)."""
        return grounding_report(self.engine, self.snapshot, self.truth)

    def to_dict(self) -> dict:
        """The ``replay --out`` JSON document (plain data)."""
        return {
            "tour": self.tour,
            "mode": self.config.mode,
            "config": self.config.model_dump(),
            "snapshot": self.snapshot.to_dict(),
            "timing": {
                "node_latency_ms": self.latency_ms(),
                "nodes": len(self.engine.nodes),
                "node_worker": self.node_worker,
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
    fork: bool = True,
) -> ReplayResult:
    """Run a whole tour through a fresh engine; ``progress`` gets the fraction of the file
    read by the node being mapped (``TourReader.fraction_read``), and 1.0 at the end.

    The nodes come from ``node_stream.tour_nodes``, in a worker process beside the
    particles when ``fork`` and that is safe: the same result, sooner on two cores. The
    engine's own node builder (``Engine.feed``'s) stays unused, its front end's counters 0.
    """
    recorder = TruthRecorder()
    with TourReader(path) as reader:
        header = reader.header
    engine = Engine(header, config)
    forked = fork and can_fork()
    for built in tour_nodes(path, config, recorder, forked):
        engine.add_node(built.node, time.perf_counter() - built.front_end_s, built.temporal)
        if progress is not None:
            progress(built.fraction_read)
    if progress is not None:
        progress(1.0)
    snapshot = engine.snapshot()
    truth = recorder.ground_truth(header, engine.nodes, 2 * config.local_map_max_range_m)
    metrics = evaluate(engine, snapshot, truth)
    return ReplayResult(name or Path(path).name, config, engine, snapshot, truth, metrics, forked)


def evaluate(engine: Engine, snapshot: Snapshot, truth: GroundTruth) -> dict:
    """The metrics of DESIGN.md that this tour's ground truth supports."""
    top = snapshot.top
    gap = engine.config.proposals.min_node_gap
    metrics: dict = {}
    if truth.has_poses and len(top.nodes) > 2 and truth.referenced.sum() > 2:
        path_length, true_length = mean_path_lengths(top, truth, gap)
        metrics |= {
            "topology_mass": topology_mass(snapshot, truth, gap),
            "ate_rmse_m": reference_ate_rmse(top.poses(), truth),
            "semantic_accuracy": semantic_accuracy(top, truth, snapshot.vocabulary),
            "region_accuracy": region_accuracy(region_scores(top, truth, snapshot.vocabulary, gap)),
            "mean_path_length_m": path_length,
            "true_mean_path_length_m": true_length,
        }
        summary = grounding_summary(grounding_report(engine, snapshot, truth))
        if summary["descriptions"]:
            metrics["allocentric"] = summary
    if top.nodes:
        metrics["loop_closures"] = loop_closure_check(top, truth, engine.verifier.measured)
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

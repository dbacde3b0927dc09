"""The bench's units of work: which tours, which (tour, seed) jobs, and one job's run.

One job is a (tour, seed) pair: its worker replays the tour in the three modes (semantic,
labels only, baseline: ``core.config.MODES``), times each replay against the tour's own
duration (replay speed = tour duration / wall time) and, for seed 0, draws the Figure 9
style side-by-side map of semantic and baseline. Workers return plain data (a
ReplayResult holds GTSAM objects, which do not pickle).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from core.evaluation.replay import ReplayResult

# --quick: whole small tour, prefixes of a long aliased one and of the real ACES log.
QUICK_TOURS: dict[str, int | None] = {"stata_floor1": None, "corridors": 5000, "aces": 4000}
QUICK_PARTICLES = 3
MODES = ("semantic", "labels", "baseline")  # core.config.MODES: the runs of every job


@dataclass(frozen=True)
class Job:
    """One unit of work: a tour file replayed in every mode with one seed."""

    tour: str
    path: Path
    seed: int
    particles: int
    figure: Path | None  # where the side-by-side map goes; None: no plot
    modes: tuple[str, ...] = MODES  # a scaling job replays the semantic mode only


def plan_tours(
    quick: bool, workdir: Path, quick_tours: dict[str, int | None] | None = None
) -> dict[str, Path]:
    """Tour name -> file to replay; in quick mode, prefixes written into ``workdir``
    (``quick_tours``: name -> messages, QUICK_TOURS unless given)."""
    from core.tours.samples import list_sample_tours, resolve_tour

    if not quick:
        return {name: resolve_tour(name) for name in list_sample_tours()}
    return {
        name: truncated_tour(resolve_tour(name), limit, workdir / f"{name}.jsonl.gz")
        for name, limit in (QUICK_TOURS if quick_tours is None else quick_tours).items()
    }


def truncated_tour(path: Path, messages: int | None, out: Path) -> Path:
    """The header and first ``messages`` messages of a tour (the tour itself if None)."""
    from core.tours.io import TourReader, write_tour

    if messages is None:
        return path
    with TourReader(path) as reader:
        write_tour(out, reader.header, itertools.islice(reader, messages))
    return out


def node_delays_s(t_due: list[float], latencies_ms: list[float]) -> list[float]:
    """Table 2's delay if the tour were fed in real time: a node waits for its predecessor.

    Node k is due at ``t_due[k]`` (tour seconds) and takes ``latencies_ms[k]`` to add;
    its delay is when it is in the map minus when it was due.
    """
    delays, busy_until = [], -np.inf
    for due, latency_ms in zip(t_due, latencies_ms):
        if not np.isfinite(due):  # the node closed by the end of the tour
            continue
        busy_until = max(due, busy_until) + latency_ms / 1e3
        delays.append(busy_until - due)
    return delays


def plan_jobs(
    tours: dict[str, Path], seeds: int, particles: int, figures: Path | None
) -> list[Job]:
    """Seed by seed, biggest tour file first (keeps both workers busy to the end)."""
    ordered = sorted(tours.items(), key=lambda item: -item[1].stat().st_size)
    return [
        Job(
            name,
            path,
            seed,
            particles,
            figures / f"{name}.png" if figures is not None and seed == 0 else None,
        )
        for seed in range(seeds)
        for name, path in ordered
    ]


def plan_scaling_jobs(tours: dict[str, Path], counts: list[int]) -> list[Job]:
    """Seed 0, semantic mode only, per tour and particle count: how many keep up."""
    return [
        Job(name, path, 0, count, None, ("semantic",))
        for count in sorted(counts, reverse=True)
        for name, path in tours.items()
    ]


def run_mode(
    path: Path, tour: str, seed: int, particles: int, mode: str, duration_s: float
) -> tuple[ReplayResult, dict]:
    """Replay once; the result and its plain-data record (metrics, timing, per-node lists,
    the top particle's allocentric groundings)."""
    from core.config import EngineConfig
    from core.evaluation.replay import replay

    config = EngineConfig(particles=particles, seed=seed).for_mode(mode)
    started = time.perf_counter()
    result = replay(path, config, name=tour, fork=False)  # the jobs at a time fill the cores
    wall_s = time.perf_counter() - started
    latencies = [t.latency_ms for t in result.engine.timings]
    due = {node.id: node.t_due for node in result.engine.nodes}
    record = {
        "metrics": result.metrics,
        "latency_ms": result.latency_ms(),
        "wall_s": wall_s,
        "tour_duration_s": duration_s,
        "replay_speed": duration_s / max(wall_s, 1e-9),
        "nodes": len(result.engine.nodes),
        "node_latencies_ms": latencies,
        "node_delays_s": node_delays_s([due[t.node] for t in result.engine.timings], latencies),
        "groundings": list(result.groundings),
    }
    return result, record


def run_job(job: Job) -> dict:
    """Worker: every mode of one (tour, seed); the side-by-side PNG when asked."""
    from core.tours.summary import summarize_tour

    duration_s = summarize_tour(job.path).duration_s
    results, records = {}, {}
    for mode in job.modes:
        results[mode], records[mode] = run_mode(
            job.path, job.tour, job.seed, job.particles, mode, duration_s
        )
    figure = None
    if job.figure is not None and job.modes == MODES:
        from app.plots import plot_side_by_side

        figure = str(plot_side_by_side(results["baseline"], results["semantic"], job.figure))
    return {
        "tour": job.tour,
        "seed": job.seed,
        "particles": job.particles,
        "scaling": job.modes != MODES,
        "figure": figure,
        **records,
    }

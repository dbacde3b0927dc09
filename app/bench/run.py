"""``semantic-maps bench``: every sample tour, semantic and baseline, over several seeds.

One job is a (tour, seed) pair: its worker replays the tour in both modes, times each
replay against the tour's own duration (replay speed = tour duration / wall time) and, for
seed 0, draws the Figure 9 style side-by-side map. Workers return plain data (a
ReplayResult holds GTSAM objects, which do not pickle). The parent aggregates the runs
into ``bench.json`` (means over seeds with their spread) and the Markdown report of
``app.bench.report``.
"""

from __future__ import annotations

import importlib.metadata
import itertools
import json
import os
import platform
import sys
import tempfile
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

WORKERS = 2
# --quick: whole small tour, prefixes of a long aliased one and of the real ACES log.
QUICK_TOURS: dict[str, int | None] = {"stata_floor1": None, "corridors": 5000, "aces": 4000}
QUICK_PARTICLES = 3
MODES = ("semantic", "baseline")


@dataclass(frozen=True)
class Job:
    """One unit of work: a tour file replayed in both modes with one seed."""

    tour: str
    path: Path
    seed: int
    particles: int
    figure: Path | None  # where the side-by-side map goes; None: no plot


def plan_tours(quick: bool, workdir: Path) -> dict[str, Path]:
    """Tour name -> file to replay; in quick mode, prefixes written into ``workdir``."""
    from core.tours.samples import list_sample_tours, resolve_tour

    if not quick:
        return {name: resolve_tour(name) for name in list_sample_tours()}
    return {
        name: truncated_tour(resolve_tour(name), limit, workdir / f"{name}.jsonl.gz")
        for name, limit in QUICK_TOURS.items()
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


def run_mode(path: Path, tour: str, seed: int, particles: int, mode: str, duration_s: float):
    """Replay once; the result and its plain-data record (metrics, timing, per-node lists)."""
    from core.config import EngineConfig
    from core.evaluation.replay import replay

    config = EngineConfig(particles=particles, seed=seed)
    config = config.for_baseline() if mode == "baseline" else config
    started = time.perf_counter()
    result = replay(path, config, name=tour)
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
    }
    return result, record


def run_job(job: Job) -> dict:
    """Worker: both modes of one (tour, seed); the side-by-side PNG when asked."""
    from core.tours.summary import summarize_tour

    duration_s = summarize_tour(job.path).duration_s
    results, records = {}, {}
    for mode in MODES:
        results[mode], records[mode] = run_mode(
            job.path, job.tour, job.seed, job.particles, mode, duration_s
        )
    figure = None
    if job.figure is not None:
        from app.plots import plot_side_by_side

        figure = str(plot_side_by_side(results["baseline"], results["semantic"], job.figure))
    return {"tour": job.tour, "seed": job.seed, "figure": figure, **records}


def run_jobs(jobs: list[Job], workers: int = WORKERS) -> list[dict]:
    """Every job in a process pool, with a progress bar over finished jobs."""
    from tqdm import tqdm

    done = []
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        futures = [pool.submit(run_job, job) for job in jobs]
        for future in tqdm(
            as_completed(futures),
            total=len(futures),
            desc="bench",
            unit="run",
            disable=not sys.stderr.isatty(),
        ):
            done.append(future.result())
    return sorted(done, key=lambda run: (run["tour"], run["seed"]))


def spread(values: Iterable) -> dict:
    """Mean, std, min and max of numbers; dicts of numbers nest key by key."""
    values = list(values)
    if not values:
        return {}
    if all(isinstance(v, dict) for v in values):
        keys = sorted({key for v in values for key in v})
        return {key: spread(v[key] for v in values if key in v) for key in keys}
    array = np.asarray(values, dtype=float)
    return {
        "mean": float(array.mean()),
        "std": float(array.std()),
        "min": float(array.min()),
        "max": float(array.max()),
    }


def summarize_runs(runs: list[dict]) -> dict:
    """The ``tours`` block of bench.json: per tour and mode, metrics and timing spreads."""
    tours: dict[str, dict] = {}
    for tour in sorted({run["tour"] for run in runs}):
        mine = [run for run in runs if run["tour"] == tour]
        tours[tour] = {
            mode: {
                "metrics": spread(run[mode]["metrics"] for run in mine),
                "timing": {
                    "node_latency_ms": spread(run[mode]["latency_ms"] for run in mine),
                    "node_delay_s": spread(_delay_stats(run[mode]) for run in mine),
                    **{
                        key: spread(run[mode][key] for run in mine)
                        for key in ("replay_speed", "wall_s", "tour_duration_s", "nodes")
                    },
                },
                "seeds": [run["seed"] for run in mine],
            }
            for mode in MODES
        }
    return tours


def _delay_stats(record: dict) -> dict[str, float]:
    delays = np.asarray(record["node_delays_s"] or [0.0])
    return {"mean": float(delays.mean()), "std": float(delays.std()), "max": float(delays.max())}


def machine_info() -> dict:
    """Where and with what the benchmark ran."""
    versions = {
        name: _version(package)
        for name, package in (
            ("numpy", "numpy"),
            ("gtsam", "gtsam"),
            ("opencv", "opencv-python-headless"),
            ("matplotlib", "matplotlib"),
            ("semantic_maps", "semantic-maps"),
        )
    }
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or None,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "versions": versions,
        "workers": WORKERS,
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def main_bench(
    quick: bool, particles: int, seeds: int, out: Path | None, report: Path | None
) -> tuple[int, str]:
    """Run the benchmark; write bench.json to ``out`` and the Markdown report to ``report``.

    ``quick`` replays QUICK_TOURS (prefixes) with QUICK_PARTICLES and seed 0 only, whatever
    ``particles`` and ``seeds`` say. Figures go to ``report.parent / "bench"`` (none without
    a report). Returns the exit status and a text summary, one line per tour and mode.
    """
    particles, seeds = (QUICK_PARTICLES, 1) if quick else (particles, seeds)
    figures = report.parent / "bench" if report is not None else None
    with tempfile.TemporaryDirectory(prefix="bench-tours-") as workdir:
        tours = plan_tours(quick, Path(workdir))
        jobs = plan_jobs(tours, seeds, particles, figures)
        started = time.perf_counter()
        runs = run_jobs(jobs)
        elapsed_s = time.perf_counter() - started
    limits = QUICK_TOURS if quick else {name: None for name in tours}
    bench = bench_document(
        runs,
        particles,
        {
            "quick": quick,
            "particles": particles,
            "seeds": seeds,
            "elapsed_s": elapsed_s,
            "tour_messages": limits,
        },
    )
    lines = [
        summary_line(tour, mode, block[mode])
        for tour, block in bench["tours"].items()
        for mode in MODES
    ]
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(bench, indent=1) + "\n", encoding="utf-8")
        lines.append(f"wrote {out}")
    if report is not None:
        from app.bench.report import write_report

        lines.append(f"wrote {write_report(bench, runs, report)}")
    lines.append(f"{len(jobs)} jobs in {elapsed_s:.0f} s")
    return 0, "\n".join(lines)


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


def bench_document(runs: list[dict], particles: int, run_info: dict) -> dict:
    """bench.json: machine, effective config, how it ran, per-tour results."""
    from core.config import EngineConfig

    return {
        "machine": machine_info(),
        "config": EngineConfig(particles=particles).model_dump(),
        "bench": run_info,
        "tours": summarize_runs(runs),
    }


def summary_line(tour: str, mode: str, block: dict) -> str:
    """``tour mode: speed, latency, topology mass, ATE`` for the terminal."""
    timing, metrics = block["timing"], block["metrics"]
    parts = [
        f"{tour} {mode}: {timing['replay_speed']['mean']:.1f}x real time",
        f"node latency {timing['node_latency_ms'].get('mean', {}).get('mean', 0):.0f} ms",
    ]
    for key, unit in (("topology_mass", ""), ("ate_rmse_m", " m")):
        if key in metrics:
            parts.append(f"{key} {metrics[key]['mean']:.3f}{unit}")
    return ", ".join(parts)

"""Speed of the mapping engine, before and after, in one run: ``python -m tests.benchmarks.speed``.

Each tour is replayed once per variant, the variants back to back so they share the
machine's load: ``before`` is the reference path (numpy matcher kernels, deep particle
copies: ``matcher.kernels = "numpy"``, ``share_particle_work = False``, in one process),
``after`` the default config (compiled kernels, copy-on-write particles) with the nodes
built in a worker process beside the particles (``core.evaluation.node_stream``);
``serial`` is ``after`` in one process, ``kernels`` the compiled kernels alone. Per tour
and variant it prints the node latency (mean, p50, p95, p99, max, wall clock, ms), the
worst node, the replay speed against the tour's own duration (wall clock, and CPU time of
the process and its worker, which a loaded machine inflates less) and the metrics, so an
unchanged map is visible beside the timing. ``--scaling 10,30,100`` adds, per tour, the
largest particle count that keeps up with real time (replay speed >= 1), after only.

Numbers only: timing claims come from here, never from a timed unit test (DESIGN.md, 12).
"""

from __future__ import annotations

import argparse
import itertools
import os
import resource
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from app.bench.calibration import calibration

VARIANTS = {  # engine config, and whether the replay forks its node building
    "before": ({"share_particle_work": False, "matcher": {"kernels": "numpy"}}, False),
    "kernels": ({"share_particle_work": False}, False),
    "serial": ({}, False),
    "after": ({}, True),
}


def _cpu_s() -> float:
    """CPU time of this process and of its finished children (a replay's node worker)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def replay_once(
    path: Path, duration_s: float, particles: int, seed: int, variant: tuple[dict, bool]
) -> dict:
    """One semantic replay: per-node latencies, speeds and the metrics."""
    from core.config import EngineConfig
    from core.evaluation.replay import replay

    settings, fork = variant
    config = EngineConfig.model_validate({"particles": particles, "seed": seed, **settings})
    wall, cpu = time.perf_counter(), _cpu_s()
    result = replay(path, config, fork=fork)
    wall, cpu = time.perf_counter() - wall, _cpu_s() - cpu
    latencies = np.array([t.latency_ms for t in result.engine.timings])
    worst = int(np.argmax(latencies))
    metrics = result.metrics
    accuracy = metrics.get("semantic_accuracy") or {}
    return {
        "latency": {
            "mean": latencies.mean(),
            **{f"p{q}": np.percentile(latencies, q) for q in (50, 95, 99)},
            "max": latencies.max(),
        },
        "worst_node": (
            result.engine.timings[worst].node,
            result.engine.timings[worst].loop_closures,
        ),
        "speed": duration_s / wall,
        "cpu_speed": duration_s / cpu,
        "topology_mass": metrics.get("topology_mass"),
        "ate_rmse_m": metrics.get("ate_rmse_m"),
        "relation_error": (metrics.get("relation_error") or {}).get("trans_mean_m"),
        "semantic_accuracy": float(np.mean(list(accuracy.values()))) if accuracy else None,
        "nodes": len(result.engine.nodes),
    }


def _value(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def row(tour: str, variant: str, run: dict) -> str:
    latency = run["latency"]
    return (
        f"| {tour} | {variant} | {run['nodes']} | "
        + " | ".join(f"{latency[k]:.1f}" for k in ("mean", "p50", "p95", "p99", "max"))
        + f" | {run['worst_node'][0]} ({run['worst_node'][1]} closures) | {run['speed']:.0f}x"
        f" | {run['cpu_speed']:.0f}x | {_value(run['topology_mass'])} | "
        f"{_value(run['ate_rmse_m'])} | {_value(run['relation_error'])} | "
        f"{_value(run['semantic_accuracy'])} |"
    )


HEADER = (
    "| tour | variant | nodes | mean ms | p50 | p95 | p99 | max | worst node | speed (wall) "
    "| speed (cpu) | topology mass | ATE m | relation error m | semantic accuracy |\n"
    "|" + "---|" * 15
)


def prefix(path: Path, messages: int | None, folder: Path) -> Path:
    """The tour, or its first ``messages`` messages written into ``folder``."""
    from core.tours.io import TourReader, write_tour

    if messages is None:
        return path
    out = folder / path.name
    with TourReader(path) as reader:
        write_tour(out, reader.header, itertools.islice(reader, messages))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    from core.tours.samples import list_sample_tours, resolve_tour
    from core.tours.summary import summarize_tour

    parser = argparse.ArgumentParser(prog="python -m tests.benchmarks.speed")
    parser.add_argument("--tours", nargs="*", default=None, help="sample tours (default: all)")
    parser.add_argument("--particles", type=int, default=10)
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--messages", type=int, default=None, help="replay only a prefix")
    parser.add_argument("--variants", default="before,after", help=f"of {list(VARIANTS)}")
    parser.add_argument("--scaling", default="", help="particle counts, e.g. 10,30,100")
    args = parser.parse_args(argv)
    variants = args.variants.split(",")
    print(f"load: {os.getloadavg()}, cpus: {os.cpu_count()}, particles: {args.particles}")
    print(f"machine speed (app/bench/calibration.py, ms): {calibration()}")
    print(HEADER)
    with tempfile.TemporaryDirectory(prefix="speed-") as folder:
        for tour in args.tours or list_sample_tours():
            path = prefix(resolve_tour(tour), args.messages, Path(folder))
            duration_s = summarize_tour(path).duration_s
            for seed, variant in itertools.product(range(args.seeds), variants):
                run = replay_once(path, duration_s, args.particles, seed, VARIANTS[variant])
                print(row(f"{tour} s{seed}", variant, run), flush=True)
            counts = [int(n) for n in args.scaling.split(",") if n]
            if counts:
                after = VARIANTS["after"]
                speeds = {n: replay_once(path, duration_s, n, 0, after)["speed"] for n in counts}
                keeping = [n for n, speed in speeds.items() if speed >= 1.0]
                print(
                    f"| {tour} | scaling | "
                    + ", ".join(f"{n}: {s:.1f}x" for n, s in speeds.items())
                    + f" | largest keeping up: {max(keeping) if keeping else 'none'} |",
                    flush=True,
                )
    print(f"load after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

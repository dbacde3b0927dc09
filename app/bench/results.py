"""bench.json: the runs aggregated per tour and mode (means over seeds with their spread),
the machine and effective config they ran with, and a line per tour and mode.
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
from collections.abc import Iterable
from datetime import UTC, datetime

import numpy as np

from app.bench.jobs import MODES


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


def machine_info(workers: int) -> dict:
    """Where and with what the benchmark ran (``workers`` jobs at a time)."""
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
        "workers": workers,
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def bench_document(runs: list[dict], particles: int, run_info: dict, workers: int) -> dict:
    """bench.json: machine, effective config, how it ran, per-tour results, and with
    scaling runs (``plan_scaling_jobs``) how many particles keep up with real time."""
    from core.config import EngineConfig

    scaling = [run for run in runs if run.get("scaling")]
    document = {
        "machine": machine_info(workers),
        "config": EngineConfig(particles=particles).model_dump(),
        "bench": run_info,
        "tours": summarize_runs([run for run in runs if not run.get("scaling")]),
    }
    return document | ({"scaling": scaling_block(scaling)} if scaling else {})


def scaling_block(runs: list[dict]) -> dict:
    """Per tour: each particle count's semantic replay speed and node latency, and the
    largest count that keeps up with real time (replay speed >= 1; None: not even one)."""
    tours: dict[str, dict] = {}
    for run in sorted(runs, key=lambda run: (run["tour"], run["particles"])):
        counts = tours.setdefault(run["tour"], {"counts": {}})["counts"]
        record = run["semantic"]
        counts[str(run["particles"])] = {
            "replay_speed": record["replay_speed"],
            "node_latency_ms": record["latency_ms"],
        }
    for block in tours.values():
        keeping = [int(n) for n, v in block["counts"].items() if v["replay_speed"] >= 1.0]
        block["largest_real_time"] = max(keeping) if keeping else None
    return tours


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

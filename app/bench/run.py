"""``semantic-maps bench``: every sample tour, semantic and baseline, over several seeds.

The jobs (``app.bench.jobs``) run in a process pool, or on Ray (``app.bench.ray_jobs``,
``--ray``); the parent aggregates their runs into ``bench.json`` (``app.bench.results``)
and the Markdown report (``app.bench.report``), the same either way.
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from app.bench.calibration import calibration
from app.bench.jobs import (
    MODES,
    QUICK_PARTICLES,
    QUICK_TOURS,
    Job,
    plan_jobs,
    plan_scaling_jobs,
    plan_tours,
    run_job,
)
from app.bench.results import bench_document, summary_line

WORKERS = 2
# Called with (jobs finished, jobs in all) as jobs finish: the CLI draws a bar with it.
Progress = Callable[[int, int], None]


def run_jobs(
    jobs: list[Job], workers: int = WORKERS, progress: Progress | None = None
) -> list[dict]:
    """Every job in a process pool; the runs sorted by tour and seed."""
    done = []
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        futures = [pool.submit(run_job, job) for job in jobs]
        for future in as_completed(futures):
            done.append(future.result())
            if progress is not None:
                progress(len(done), len(futures))
    return sorted(done, key=lambda run: (run["tour"], run["seed"]))


def main_bench(
    quick: bool,
    particles: int,
    seeds: int,
    out: Path | None,
    report: Path | None,
    progress: Progress | None = None,
    ray_address: str | None = None,
    quick_tours: dict[str, int | None] | None = None,
    scaling: list[int] | None = None,
) -> tuple[int, str]:
    """Run the benchmark; write bench.json to ``out`` and the Markdown report to ``report``.

    ``quick`` replays QUICK_TOURS (prefixes) with QUICK_PARTICLES and seed 0 only, whatever
    ``particles`` and ``seeds`` say. Figures go to ``report.parent / "bench"`` (none without
    a report). ``ray_address``: run the jobs on Ray ("local": a local instance) instead
    of the process pool. ``quick_tours`` replaces QUICK_TOURS (name -> messages).
    ``scaling``: particle counts replayed once more (seed 0, semantic) per tour, for the
    largest count that keeps up with real time.
    Returns the exit status and a text summary, one line per tour and mode.
    """
    particles, seeds = (QUICK_PARTICLES, 1) if quick else (particles, seeds)
    figures = report.parent / "bench" if report is not None else None
    with tempfile.TemporaryDirectory(prefix="bench-tours-") as workdir:
        quick_tours = QUICK_TOURS if quick_tours is None else quick_tours
        tours = plan_tours(quick, Path(workdir), quick_tours)
        jobs = plan_jobs(tours, seeds, particles, figures) + plan_scaling_jobs(tours, scaling or [])
        machine_speed = {"before": calibration()}  # before the jobs load the machine
        started = time.perf_counter()
        if ray_address is None:
            runs, workers = run_jobs(jobs, progress=progress), WORKERS
        else:
            from app.bench.ray_jobs import run_jobs_on_ray

            runs, workers = run_jobs_on_ray(jobs, ray_address, progress)
        elapsed_s = time.perf_counter() - started
        machine_speed["after"] = calibration()  # it drifts: this machine minutes later
    run_info = {
        "quick": quick,
        "particles": particles,
        "seeds": seeds,
        "elapsed_s": elapsed_s,
        "tour_messages": quick_tours if quick else {name: None for name in tours},
        "executor": "process pool" if ray_address is None else f"ray ({ray_address})",
        "scaling_particles": sorted(scaling or []),
        "calibration_ms": machine_speed,
    }
    bench = bench_document(runs, particles, run_info, workers)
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

        replays = [run for run in runs if not run["scaling"]]
        lines.append(f"wrote {write_report(bench, replays, report)}")
    lines.append(f"{len(jobs)} jobs in {elapsed_s:.0f} s")
    return 0, "\n".join(lines)

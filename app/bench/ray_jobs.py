"""``semantic-maps bench --ray``: the same jobs as the process pool, as Ray tasks.

Each job is one task needing one CPU, so a cluster runs as many at once as it has CPUs.
Workers may be other machines: a job's tour file travels with it through Ray's object
store and is written to the worker's own temporary directory, and its side-by-side figure
comes back as PNG bytes that the driver writes where the pool's worker would have. Every
node needs the same semantic-maps installed (``pip install 'semantic-maps[ray]'``, or the
same image); ``ray`` is an optional extra, imported only here.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Callable
from pathlib import Path

from app.bench.jobs import Job, run_job

LOCAL = "local"  # --ray without an address: start a Ray instance on this machine


def run_jobs_on_ray(
    jobs: list[Job], address: str, progress: Callable[[int, int], None] | None = None
) -> tuple[list[dict], int]:
    """Every job as a Ray task; the runs sorted by tour and seed, as ``run_jobs`` sorts
    them, and the cluster's CPU count (how many ran at once). ``address`` "local" starts
    a private instance (``ray.init()``), else it joins that cluster (e.g. ``auto`` or
    ``ray://head:10001``)."""
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if address == LOCAL:
            ray.init(include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        cpus = int(ray.cluster_resources().get("CPU", 1))
        task = ray.remote(num_cpus=1)(_run_shipped_job)
        tours = {path: ray.put(path.read_bytes()) for path in {job.path for job in jobs}}
        pending = [task.remote(job, tours[job.path]) for job in jobs]
        runs = []
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            runs.append(_land_figure(*ray.get(ready[0])))
            if progress is not None:
                progress(len(runs), len(jobs))
    finally:
        if started_here:
            ray.shutdown()
    return sorted(runs, key=lambda run: (run["tour"], run["seed"])), cpus


def _run_shipped_job(job: Job, tour_bytes: bytes) -> tuple[dict, Job, bytes | None]:
    """On a worker: the tour written locally, the job run, its figure read back."""
    with tempfile.TemporaryDirectory(prefix="bench-ray-") as folder:
        local_path = Path(folder) / job.path.name
        local_path.write_bytes(tour_bytes)
        figure = Path(folder) / "figure.png" if job.figure is not None else None
        run = run_job(dataclasses.replace(job, path=local_path, figure=figure))
        png = figure.read_bytes() if figure is not None and figure.exists() else None
    return run, job, png


def _land_figure(run: dict, job: Job, png: bytes | None) -> dict:
    """Write a returned figure where the job asked for it (on the driver)."""
    if png is None or job.figure is None:
        return run
    job.figure.parent.mkdir(parents=True, exist_ok=True)
    job.figure.write_bytes(png)
    return {**run, "figure": str(job.figure)}

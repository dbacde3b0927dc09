"""How fast the machine is now: three fixed workloads, timed around a benchmark's jobs.

The 2-core machines these benchmarks run on differ from day to day: stop 28's engine
(0442711, in one process) gave campus_large 18.6 ms a node on one day and 31.8 ms on
another; and within a day the Python workload below took from 22 to 43 ms in runs minutes
apart. A benchmark's before/after columns share the machine and compare fairly; two
reports of different days do not, unless each says how fast its machine was. These
workloads never change with the project, so their times measure the machine alone, each in
the kind of work the engine does:

- ``python_ms``: interpreted code, a Dijkstra with ``heapq`` over a fixed grid graph (the
  engine's glue: dicts, tuples, floats, calls);
- ``numpy_calls_ms``: many numpy calls on 3x3 arrays (per-call overhead, as in a particle's
  pose algebra);
- ``bulk_ms``: large numpy sorts (compiled throughput on one core, as in GTSAM's and the
  kernels' inner loops).

Each is the median of ``REPEATS`` runs, in milliseconds, and one call is a snapshot of a
second or so (``semantic-maps bench`` takes one before its jobs and one after): a report
of another day scaled by these ratios is a fair guess, not a measurement.
"""

from __future__ import annotations

import heapq
import statistics
import time
from collections.abc import Callable

import numpy as np

REPEATS = 5
_GRID = 120  # the Dijkstra's grid: 14,400 nodes, 4-connected


def calibration() -> dict[str, float]:
    """Median milliseconds of each fixed workload (module text)."""
    return {
        "python_ms": _median_ms(_dijkstra),
        "numpy_calls_ms": _median_ms(_small_numpy),
        "bulk_ms": _median_ms(_bulk_numpy),
    }


def _median_ms(workload: Callable[[], object]) -> float:
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        workload()
        times.append((time.perf_counter() - start) * 1e3)
    return round(statistics.median(times), 3)


def _dijkstra() -> float:
    """Shortest paths from a corner of a grid whose edge lengths follow a fixed formula."""
    n = _GRID * _GRID
    dist = [float("inf")] * n
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        row, col = divmod(u, _GRID)
        for v in (
            u - _GRID if row else -1,
            u + _GRID if row < _GRID - 1 else -1,
            u - 1 if col else -1,
            u + 1 if col < _GRID - 1 else -1,
        ):
            if v < 0:
                continue
            candidate = d + 1.0 + ((u * 7 + v * 13) % 10) / 10.0
            if candidate < dist[v]:
                dist[v] = candidate
                heapq.heappush(heap, (candidate, v))
    return dist[-1]


def _small_numpy() -> float:
    """Composing and inverting 3x3 rotations, one call at a time."""
    total = np.zeros((3, 3))
    for k in range(4000):
        angle = 0.001 * k
        c, s = np.cos(angle), np.sin(angle)
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        total += np.linalg.solve(rotation, rotation @ rotation.T)
    return float(total.trace())


def _bulk_numpy() -> float:
    """A sort of a million numbers and an argsort of a fifth of them, from a fixed seed (one
    thread, whatever BLAS is allowed)."""
    values = np.random.default_rng(0).standard_normal(1_000_000)
    return float(np.sort(values)[500_000] + np.argsort(values[:200_000])[100_000])

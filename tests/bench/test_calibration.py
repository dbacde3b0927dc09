"""The machine-speed calibration: fixed workloads with fixed answers, and its report line.
Its times are read, not asserted (DESIGN.md, style 12): only that they are times."""

from __future__ import annotations

import math

from app.bench import calibration as machine
from app.bench.report import machine_section


def test_each_workload_computes_the_same_answer_every_run() -> None:
    # the work timed never depends on the day: the same result twice, and a real one
    first = (machine._dijkstra(), machine._small_numpy(), machine._bulk_numpy())
    assert first == (machine._dijkstra(), machine._small_numpy(), machine._bulk_numpy())
    corner = 2 * (machine._GRID - 1)  # steps to the far corner, each 1.0 to 1.9 long
    assert corner <= first[0] <= 1.9 * corner
    assert all(math.isfinite(value) for value in first)


def test_calibration_times_each_workload_in_milliseconds() -> None:
    speed = machine.calibration()
    assert set(speed) == {"python_ms", "numpy_calls_ms", "bulk_ms"}
    assert all(isinstance(v, float) and 0 < v < 60_000 for v in speed.values())


def _bench(run: dict) -> dict:
    machine_info = {"platform": "Linux", "cpu_count": 2, "python": "3.11", "date": "today"}
    machine_info |= {"versions": {"numpy": "2"}, "workers": 2}
    run = {"quick": True, "particles": 3, "seeds": 1, "elapsed_s": 1.0, "tour_messages": {}} | run
    return {"machine": machine_info, "bench": run, "config": {"particles": 3}}


def test_the_report_says_how_fast_the_machine_was_when_it_was_measured() -> None:
    before = {"python_ms": 31.25, "numpy_calls_ms": 64.0, "bulk_ms": 92.5}
    after = {"python_ms": 40.0, "numpy_calls_ms": 70.0, "bulk_ms": 99.0}
    lines = machine_section(_bench({"calibration_ms": {"before": before, "after": after}}))
    line = next(line for line in lines if line.startswith("- machine speed"))
    assert "before the jobs Python 31.2, numpy calls 64.0, bulk numpy 92.5;" in line
    assert "after the jobs Python 40.0, numpy calls 70.0, bulk numpy 99.0;" in line
    # a bench.json from before the calibration has no such line, and still reports
    assert not any("machine speed" in line for line in machine_section(_bench({})))

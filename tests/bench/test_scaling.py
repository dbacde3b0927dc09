"""``bench --scaling``: the largest particle count that keeps up with real time, per tour."""

from __future__ import annotations

from pathlib import Path

from app.bench.jobs import MODES, plan_scaling_jobs, run_job
from app.bench.report import scaling_section
from app.bench.results import bench_document


def _run(tour: str, particles: int, speed: float) -> dict:
    latency = {"mean": 1e3 / speed, "std": 0.0, "p50": 1.0, "p95": 1.0, "p99": 1.0, "max": 1.0}
    record = {"replay_speed": speed, "latency_ms": latency}
    return {"tour": tour, "seed": 0, "particles": particles, "scaling": True, "semantic": record}


def test_scaling_jobs_replay_the_semantic_mode_once_per_count(tmp_path: Path) -> None:
    jobs = plan_scaling_jobs({"a": tmp_path / "a", "b": tmp_path / "b"}, [10, 100])
    assert [(j.tour, j.particles, j.seed, j.modes) for j in jobs] == [
        ("a", 100, 0, ("semantic",)),
        ("b", 100, 0, ("semantic",)),
        ("a", 10, 0, ("semantic",)),
        ("b", 10, 0, ("semantic",)),
    ]
    assert all(j.figure is None for j in jobs) and MODES != jobs[0].modes


def test_largest_count_keeping_up_is_in_bench_json_and_the_report() -> None:
    runs = [_run("a", 10, 40.0), _run("a", 100, 1.5), _run("a", 300, 0.6), _run("b", 10, 0.5)]
    info = {"scaling_particles": [10, 100, 300]}
    bench = bench_document(runs, 10, info, 2)
    assert bench["tours"] == {}
    assert bench["scaling"]["a"]["largest_real_time"] == 100
    assert bench["scaling"]["b"]["largest_real_time"] is None
    assert bench["scaling"]["a"]["counts"]["300"]["replay_speed"] == 0.6
    text = "\n".join(scaling_section(bench))
    assert "| a | 40.0x, 25 ms | 1.5x, 667 ms | 0.6x, 1667 ms | 100 |" in text
    assert "| b | 0.5x, 2000 ms | - | - | None |" in text


def test_a_real_scaling_job_keeps_only_the_semantic_replay(tmp_path: Path) -> None:
    from app.bench.jobs import truncated_tour
    from core.tours.samples import resolve_tour

    path = truncated_tour(resolve_tour("stata_floor1"), 600, tmp_path / "stata.jsonl.gz")
    run = run_job(plan_scaling_jobs({"stata_floor1": path}, [2])[0])
    assert run["scaling"] and run["particles"] == 2 and run["figure"] is None
    assert set(MODES) & set(run) == {"semantic"}
    assert run["semantic"]["replay_speed"] > 0 and run["semantic"]["nodes"] >= 2

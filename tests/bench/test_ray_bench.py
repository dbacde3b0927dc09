"""``bench --ray`` on a local Ray instance: the same bench.json and report as the pool."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.bench.run import main_bench

pytest.importorskip("ray")

TOURS = {"stata_floor1": 1500, "corridors": 1000}  # a two-tour prefix


def _bench(folder: Path, ray_address: str | None) -> tuple[dict, str]:
    out, report = folder / "bench.json", folder / "BENCHMARKS.md"
    progress: list[tuple[int, int]] = []
    code, _ = main_bench(
        True,
        3,
        1,
        out,
        report,
        lambda done, total: progress.append((done, total)),
        ray_address=ray_address,
        quick_tours=TOURS,
    )
    assert code == 0 and progress[-1] == (len(TOURS), len(TOURS))
    return json.loads(out.read_text()), report.read_text()


def _shape(tree: object) -> object:
    """The key structure of a JSON tree (leaves replaced by their type)."""
    if isinstance(tree, dict):
        return {key: _shape(value) for key, value in tree.items()}
    if isinstance(tree, list):
        return [_shape(value) for value in tree]
    return type(tree).__name__


def test_ray_gives_the_pools_bench_json_and_report(tmp_path: Path) -> None:
    pool, pool_report = _bench(tmp_path / "pool", None)
    ray, ray_report = _bench(tmp_path / "ray", "local")
    assert _shape(ray) == _shape(pool)
    assert (pool["bench"]["executor"], ray["bench"]["executor"]) == ("process pool", "ray (local)")
    assert ray["machine"]["workers"] >= 1 and ray["config"] == pool["config"]
    assert set(ray["tours"]) == set(TOURS)
    for tour, modes in pool["tours"].items():
        for mode, block in modes.items():
            # same seed, same config: the runs are deterministic, so the metrics are equal
            assert ray["tours"][tour][mode]["metrics"] == block["metrics"]
            assert ray["tours"][tour][mode]["timing"]["nodes"] == block["timing"]["nodes"]
    for folder, report in ((tmp_path / "pool", pool_report), (tmp_path / "ray", ray_report)):
        figures = sorted(p.name for p in (folder / "bench").glob("*.png"))
        assert figures == sorted(["latency.png", *(f"{t}.png" for t in TOURS)])
        assert "## Machine and configuration" in report
    assert "(ray (local))" in ray_report and "(process pool)" in pool_report

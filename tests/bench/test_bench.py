"""semantic-maps bench --quick: the structure of bench.json and of the Markdown report
(tables present, figure files written). Timings are not asserted (DESIGN.md, style 12)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from app.bench.comparison import not_better
from app.bench.jobs import MODES, QUICK_PARTICLES, QUICK_TOURS, node_delays_s
from app.bench.results import spread
from app.bench.run import main_bench

SPREAD_KEYS = {"mean", "std", "min", "max"}
LATENCY_KEYS = {"mean", "std", "p50", "p95", "p99", "max"}


PROGRESS: list[tuple[int, int]] = []


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, str, Path, str]:
    folder = tmp_path_factory.mktemp("bench")
    out, report = folder / "bench.json", folder / "docs" / "BENCHMARKS.md"
    code, text = main_bench(
        quick=True,
        particles=10,
        seeds=3,
        out=out,
        report=report,
        progress=lambda done, total: PROGRESS.append((done, total)),
    )
    assert code == 0
    return json.loads(out.read_text()), report.read_text(), report, text


def _leaves_are_spreads(tree: dict) -> bool:
    if set(tree) == SPREAD_KEYS:
        return all(isinstance(v, float) for v in tree.values())
    return all(isinstance(v, dict) and _leaves_are_spreads(v) for v in tree.values())


def test_machine_and_effective_config_are_recorded(bench) -> None:
    data = bench[0]
    assert {"platform", "cpu_count", "python", "date"} <= set(data["machine"])
    assert {"numpy", "gtsam", "opencv"} <= set(data["machine"]["versions"])
    assert data["machine"]["versions"]["numpy"] == np.__version__
    assert data["config"]["particles"] == QUICK_PARTICLES and data["config"]["mode"] == "semantic"
    speed = data["bench"]["calibration_ms"]  # how fast the machine was (test_calibration)
    assert set(speed) == {"before", "after"}
    assert all(set(ms) == {"python_ms", "numpy_calls_ms", "bulk_ms"} for ms in speed.values())
    assert data["bench"] | {"elapsed_s": 0, "calibration_ms": speed} == {
        "quick": True,
        "particles": QUICK_PARTICLES,
        "seeds": 1,
        "elapsed_s": 0,
        "tour_messages": QUICK_TOURS,
        "executor": "process pool",
        "scaling_particles": [],
        "calibration_ms": speed,
    }


def test_every_quick_tour_has_both_modes_with_metrics_and_timing(bench) -> None:
    tours = bench[0]["tours"]
    assert set(tours) == set(QUICK_TOURS)
    for block in tours.values():
        assert set(block) == set(MODES)
        for mode in MODES:
            assert block[mode]["seeds"] == [0]
            timing = block[mode]["timing"]
            assert set(timing) == {
                "node_latency_ms",
                "node_delay_s",
                "replay_speed",
                "wall_s",
                "tour_duration_s",
                "nodes",
            }
            assert set(timing["node_latency_ms"]) == LATENCY_KEYS
            assert set(timing["node_delay_s"]) == {"mean", "std", "max"}
            assert timing["nodes"]["mean"] > 2
            assert _leaves_are_spreads(timing) and _leaves_are_spreads(block[mode]["metrics"])


def test_metric_keys_match_replay_out(bench) -> None:
    tours = bench[0]["tours"]
    simulated = {
        "topology_mass",
        "ate_rmse_m",
        "semantic_accuracy",
        "mean_path_length_m",
        "true_mean_path_length_m",
        "loop_closures",
        "region_accuracy",
    }
    for mode in MODES:
        assert set(tours["stata_floor1"][mode]["metrics"]) == simulated
        # the corridors guide speaks allocentrically; the baseline does not listen
        allocentric = {"allocentric"} if mode != "baseline" else set()
        assert set(tours["corridors"][mode]["metrics"]) == simulated | allocentric
        assert set(tours["aces"][mode]["metrics"]) == {"relation_error", "loop_closures"}
        # ACES has no reference poses: the closures are counted, not checked
        assert set(tours["aces"][mode]["metrics"]["loop_closures"]) == {
            "accepted",
            "metric",
            "semantic",
        }
        assert "disagree" in tours["stata_floor1"][mode]["metrics"]["loop_closures"]
        assert {"trans_mean_m", "rot_mean_deg", "relations_used"} <= set(
            tours["aces"][mode]["metrics"]["relation_error"]
        )
    assert tours["stata_floor1"]["semantic"]["metrics"]["semantic_accuracy"]
    regions = tours["stata_floor1"]["semantic"]["metrics"]["region_accuracy"]
    keys = {"region", "places", "all_nodes", "regions", "inaccurate", "misplaced", "duplicated"}
    assert keys == set(regions)
    assert set(regions["region"]) <= set(regions["all_nodes"])


def test_report_has_the_tables_and_its_figures_exist(bench) -> None:
    _, text, report, _ = bench
    for heading in (
        "## Replay speed",
        "## Table 2",
        "## Table 3",
        "## Allocentric",
        "## Table 4",
        "## Topology mass",
        "## Relation error",
        "## Real logs",
        "## Where a run is not better",
        "### labels only against baseline (allocentric labels)",
        "### Each description (seed 0)",
        "## Machine and configuration",
    ):
        assert heading in text
    allocentric = text.split("## Allocentric")[1].split("\n## ")[0]
    assert "| corridors | labels only |" in allocentric and "| stata_floor1 |" not in allocentric
    assert "| corridors | semantic | The lobby is down the hallway | " in allocentric
    table3 = text.split("## Table 3")[1].split("\n## ")[0]
    runs = ("baseline", "labels only", "semantic")
    header = " | ".join(
        ["| tour", "type", *(f"per {w} {r}" for w in ("region", "place") for r in runs)]
        + ["paper baseline", "paper SG |"]
    )
    assert header in table3
    assert "per node labels only" in table3 and "all nodes semantic" in table3
    for paper_value in ("0.682 / 2.726", "41.59 / 23.50", "0.044 m", "0.173 m"):
        assert paper_value in text
    for tour in QUICK_TOURS:
        assert re.search(rf"^\| {tour} \| ", text, re.MULTILINE)
    figures = re.findall(r"!\[[^]]*\]\(([^)]+)\)", text)
    assert len(figures) == 1 + len(QUICK_TOURS)
    for figure in figures:
        path = report.parent / figure
        assert path.parent == report.parent / "bench"
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_summary_text_has_a_line_per_tour_and_mode(bench) -> None:
    lines = bench[3].splitlines()
    for tour in QUICK_TOURS:
        for mode in MODES:
            assert any(line.startswith(f"{tour} {mode}: ") for line in lines)


def test_progress_counts_finished_jobs(bench) -> None:
    jobs = len(QUICK_TOURS)
    assert PROGRESS == [(done, jobs) for done in range(1, jobs + 1)]


def test_spread_nests_dicts_and_skips_missing_keys() -> None:
    stats = spread([{"a": 1.0, "b": {"c": 2.0}}, {"a": 3.0, "b": {"c": 2.0}}, {"a": 5.0}])
    assert stats["a"] == pytest.approx(
        {"mean": 3.0, "std": np.std([1, 3, 5]), "min": 1.0, "max": 5.0}
    )
    assert stats["b"] == {"c": {"mean": 2.0, "std": 0.0, "min": 2.0, "max": 2.0}}
    assert spread([]) == {}


def test_real_time_delay_queues_behind_a_slow_node() -> None:
    # Due at 0, 1, 2 s; the first takes 2.5 s, so the next two wait for it.
    delays = node_delays_s([0.0, 1.0, 2.0, float("inf")], [2500.0, 100.0, 100.0, 50.0])
    assert delays == pytest.approx([2.5, 1.6, 0.7])


def test_not_better_compares_means_in_each_metrics_direction() -> None:
    def s(value: float) -> dict:
        return {"mean": value, "std": 0.0, "min": value, "max": value}

    def metrics(mass: float, ate: float, path: float, gym: float) -> dict:
        return {
            "metrics": {
                "topology_mass": s(mass),
                "ate_rmse_m": s(ate),
                "mean_path_length_m": s(path),
                "true_mean_path_length_m": s(31.0),
                "region_accuracy": {"region": {"gym": s(gym)}, "all_nodes": {"gym": s(0.1)}},
            }
        }

    tours = {
        "t": {
            "semantic": metrics(0.9, 2.0, 30.0, 0.5),
            "labels": metrics(0.1, 1.0, 40.0, 0.6),
            "baseline": metrics(0.1, 1.0, 40.0, 0.5),
        }
    }
    assert not_better(tours) == [
        "t: ate_rmse_m semantic worse than baseline",
        "t: region_accuracy[gym] semantic equal to baseline",
    ]
    assert not_better(tours, "semantic", "labels") == [
        "t: ate_rmse_m semantic worse than labels only",
        "t: region_accuracy[gym] semantic worse than labels only",
    ]
    assert not_better(tours, "labels", "baseline") == [
        "t: topology_mass labels only equal to baseline",
        "t: ate_rmse_m labels only equal to baseline",
        "t: mean_path_length_m labels only equal to baseline",
    ]


def _s(value: float, std: float = 0.0) -> dict:
    return {"mean": value, "std": std, "min": value - std, "max": value + std}


def _block(metrics: dict, latency_mean: float, latency_p99: float) -> dict:
    return {
        "metrics": metrics,
        "timing": {"node_latency_ms": {"mean": _s(latency_mean), "p99": _s(latency_p99)}},
    }


def test_real_logs_section_on_a_hand_made_bench_document(tmp_path: Path) -> None:
    from app.bench.figures import figures_section
    from app.bench.real_logs import real_logs_section

    closures = {"accepted": _s(60.0, 2.0), "checked": _s(58.0), "disagree": _s(1.0, 0.5)}
    tours = {
        "aces": {
            mode: _block(
                {
                    "relation_error": {"trans_mean_m": _s(0.058, 0.002)},
                    "loop_closures": {"accepted": _s(12.0)},
                },
                80.0,
                300.0,
            )
            for mode in MODES
        },
        "intel": {
            "semantic": _block(
                {"ate_rmse_m": _s(0.2134, 0.01), "loop_closures": closures}, 95.04, 410.0
            ),
            "baseline": _block({"ate_rmse_m": _s(0.25), "loop_closures": closures}, 90.0, 400.0),
        },
        "stata_floor1": {mode: _block({"ate_rmse_m": _s(0.3)}, 20.0, 50.0) for mode in MODES},
    }
    figure = tmp_path / "bench" / "intel.png"
    runs = [
        {"tour": "intel", "seed": 0, "figure": str(figure)},
        {"tour": "stata_floor1", "seed": 0, "figure": str(tmp_path / "bench" / "s.png")},
    ]
    text = "\n".join(real_logs_section(tours, runs, tmp_path))
    assert text.startswith("## Real logs\n")
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    assert rows[1:] == [
        "| aces | semantic | – | 0.058 ± 0.002 | 12.0 ± 0.0 | no reference | 80.0 ± 0.0 "
        "| 300.0 ± 0.0 | 0.173 / 0.060 / 0.044 |",
        "| aces | baseline | – | 0.058 ± 0.002 | 12.0 ± 0.0 | no reference | 80.0 ± 0.0 "
        "| 300.0 ± 0.0 | 0.173 / 0.060 / 0.044 |",
        "| intel | semantic | 0.213 ± 0.010 | – | 60.0 ± 2.0 | 1.0 ± 0.5 of 58.0 ± 0.0 "
        "| 95.0 ± 0.0 | 410.0 ± 0.0 | 0.220 / 0.070 / 0.031 |",
        "| intel | baseline | 0.250 ± 0.000 | – | 60.0 ± 2.0 | 1.0 ± 0.5 of 58.0 ± 0.0 "
        "| 90.0 ± 0.0 | 400.0 ± 0.0 | 0.220 / 0.070 / 0.031 |",
    ]
    assert "stata_floor1" not in text and "not surveyed truth" in text
    assert "![intel](bench/intel.png)" in text
    # the real log's map is shown in its own section, not again among the figures
    figures = "\n".join(figures_section(runs, tmp_path / "bench" / "latency.png", tmp_path))
    assert "![stata_floor1](bench/s.png)" in figures and "intel.png" not in figures


def test_published_figures_cover_every_real_log() -> None:
    from app.bench.paper import KUMMERLE_M, REAL_LOGS

    assert set(KUMMERLE_M) == set(REAL_LOGS)
    assert KUMMERLE_M["mit_csail"] == {
        "scan matching": 0.106,
        "RBPF": 0.049,
        "graph mapping": 0.004,
    }
    assert KUMMERLE_M["killian_court"]["scan matching"] == 1.651

"""The text `semantic-maps replay` prints: map size, metrics, one line per description."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from app.cli.main import main
from app.cli.replay import describe, format_result, loop_closure_text
from core.config import EngineConfig
from core.evaluation.groundings import GroundingEntry
from core.evaluation.replay import ReplayResult, replay


@pytest.fixture(scope="module")
def result(stata_floor1_start: Path) -> ReplayResult:
    return replay(stata_floor1_start, EngineConfig(particles=3, seed=0), name="stata_floor1")


def test_result_text_names_size_closures_and_every_metric(result: ReplayResult) -> None:
    top, lines = result.snapshot.top, format_result(result).splitlines()
    metric, semantic = (sum(e.kind == kind for e in top.edges) for kind in ("metric", "semantic"))
    assert lines[0] == (
        f"stata_floor1 (semantic, 3 particles, seed 0): {len(top.nodes)} nodes, top particle "
        f"{top.index} (weight {top.weight:.2f}), loop closures: {metric} metric, "
        f"{semantic} semantic"
    )
    groups = result.snapshot.topology_groups
    assert lines[1] == f"topologies: {len(groups)}, heaviest holds {groups[0].mass:.2f}"
    assert lines[2].startswith("node latency ms: mean ")
    built = "a worker process" if result.node_worker else "this process"
    assert lines[2].endswith(f"; nodes built in {built}")
    metrics = result.metrics
    accuracy = ", ".join(f"{k} {v:.3g}" for k, v in metrics["semantic_accuracy"].items())
    regions = metrics["region_accuracy"]
    per_region = ", ".join(f"{k} {v:.3g}" for k, v in regions["region"].items())
    places = ", ".join(f"{k} {v:.3g}" for k, v in regions["places"].items())
    all_nodes = ", ".join(f"{k} {v:.3g}" for k, v in regions["all_nodes"].items())
    assert lines[3:] == [
        f"topology_mass: {metrics['topology_mass']:.3f}",
        f"ate_rmse_m: {metrics['ate_rmse_m']:.3f}",
        f"semantic_accuracy: {accuracy or 'none'}",
        f"region_accuracy (Table 3, per region language labelled): {per_region or 'none'}",
        f"region_accuracy (Table 3, per place language labelled): {places or 'none'}",
        f"region_accuracy over all nodes of each region: {all_nodes or 'none'}",
        f"regions scored uniform (wrong map, paper 5.8): {regions['inaccurate']} of "
        f"{regions['regions']} ({regions['misplaced']} misplaced, {regions['duplicated']} "
        "duplicated by a missed loop closure)",
        f"mean_path_length_m: {metrics['mean_path_length_m']:.3f}",
        f"true_mean_path_length_m: {metrics['true_mean_path_length_m']:.3f}",
        loop_closure_text(metrics["loop_closures"]),
    ]


def test_replay_command_prints_the_result_and_writes_its_json(
    stata_floor1_start: Path, result: ReplayResult, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "r.json"
    argv = ["replay", str(stata_floor1_start), "--particles", "3", "--seed", "0", "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out.splitlines()
    expected = format_result(result).replace("stata_floor1 (", f"{stata_floor1_start} (", 1)
    assert [line for line in printed if "latency" not in line] == [
        line for line in expected.splitlines() if "latency" not in line
    ] + [f"wrote {out}"]
    written, same = json.loads(out.read_text()), json.loads(json.dumps(result.to_dict()))
    assert written["tour"] == str(stata_floor1_start)
    for document in (written, same):
        del document["timing"], document["tour"]
    assert written == same


def test_replay_command_runs_the_labels_only_mode(
    stata_floor1_start: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "labels.json"
    argv = [
        "replay",
        str(stata_floor1_start),
        "--particles",
        "2",
        "--mode",
        "labels",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    assert f"{stata_floor1_start} (labels, 2 particles, seed 0)" in capsys.readouterr().out
    written = json.loads(out.read_text())
    assert written["mode"] == "labels"
    assert written["config"]["proposals"]["semantic"] is False
    assert written["config"]["labels"]["allocentric"] is True
    edges = [e for p in written["snapshot"]["particles"] for e in p["edges"]]
    assert edges and not any(e["kind"] == "semantic" for e in edges)
    with pytest.raises(SystemExit):  # one mode: --baseline is --mode baseline
        main(["replay", str(stata_floor1_start), "--baseline", "--mode", "labels"])


WAITING: GroundingEntry = {
    "text": "The lab is down the hallway",
    "said_at_node": 53,
    "applied_at_node": None,
}
APPLIED: GroundingEntry = {
    "text": "The conference room is next to Carrie's office",
    "said_at_node": 17,
    "applied_at_node": 27,
    "likeliest_figure_node": 19,
    "likelihood": 0.4,
    "figure_region": "carrie",
    "figure_region_label": "Carrie's office",
}


def test_describe_says_when_and_where() -> None:
    assert describe(WAITING) == "'The lab is down the hallway' said at node 53: still waiting"
    assert describe(APPLIED) == (
        '"The conference room is next to Carrie\'s office" said at node 17: applied at node '
        "27, likeliest figure node 19 (region carrie)"
    )


def test_describe_adds_the_meant_region_and_the_share_there() -> None:
    waiting = WAITING | {"meant_region": "lab36", "meant_region_first_node": 61}
    assert describe(waiting).endswith("still waiting; meant lab36, first reached at node 61")
    applied = APPLIED | {
        "meant_region": "conf32",
        "meant_region_first_node": None,
        "correct": False,
        "share_in_meant_region": 0.0,
    }
    assert describe(applied).endswith(
        "(region carrie); meant conf32, first reached at node never, 0% of the update there"
    )


def test_the_command_builds_nodes_in_a_worker_process(stata_floor1_start: Path) -> None:
    """In a fresh interpreter (no other threads, so it may fork), progress bar and all."""
    script = "import sys; from app.cli.main import main; sys.exit(main())"
    command = [sys.executable, "-c", script, "replay", str(stata_floor1_start), "--particles", "2"]
    out = subprocess.run(command, capture_output=True, text=True, check=True, timeout=600)
    latency = next(line for line in out.stdout.splitlines() if line.startswith("node latency"))
    assert latency.endswith("; nodes built in a worker process")

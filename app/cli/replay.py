"""Mapping a tour: ``replay``, and the text it prints about the result."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from core.evaluation.groundings import GroundingEntry
    from core.evaluation.replay import ReplayResult


def format_result(result: ReplayResult) -> str:
    """Map size, loop closures, timing, metrics, and a line per allocentric description of
    the top particle (``describe``)."""
    snapshot, config = result.snapshot, result.config
    top = snapshot.top
    kinds = {kind: sum(e.kind == kind for e in top.edges) for kind in ("metric", "semantic")}
    lines = [
        f"{result.tour} ({config.mode}, {config.particles} particles, "
        f"seed {config.seed}): {len(top.nodes)} nodes, top particle "
        f"{top.index} (weight {top.weight:.2f}), loop closures: "
        f"{kinds['metric']} metric, {kinds['semantic']} semantic",
        f"topologies: {len(snapshot.topology_groups)}, heaviest holds "
        f"{snapshot.topology_groups[0].mass:.2f}"
        if top.nodes
        else "no nodes",
        "node latency ms: "
        + ", ".join(f"{k} {v:.1f}" for k, v in result.latency_ms().items())
        + f"; nodes built in {'a worker process' if result.node_worker else 'this process'}",
    ]
    lines += [
        loop_closure_text(value)
        if name == "loop_closures"
        else region_accuracy_text(value)
        if name == "region_accuracy"
        else f"{name}: {_metric_text(value)}"
        for name, value in result.metrics.items()
    ]
    return "\n".join(lines + ["  " + describe(entry) for entry in result.groundings])


def loop_closure_text(check: dict[str, int]) -> str:
    """The ``loop_closures`` metric in words: how many of the accepted ones (counted on the
    first line) were checked against the reference, and how many disagree with it."""
    if "checked" not in check:
        return "loop closures against the reference: no reference poses"
    return (
        f"loop closures against the reference: {check['checked']} of {check['accepted']} "
        f"checked (both nodes referenced), {check['disagree']} disagree by > 0.5 m or 5 deg "
        f"({check['disagree_metric']} metric, {check['disagree_semantic']} semantic)"
    )


def region_accuracy_text(accuracy: dict) -> str:
    """The ``region_accuracy`` metric in words: Table 3's figure per true region and per
    place, the one over all nodes, and how many regions the wrong-map rule scored uniform."""
    return (
        f"region_accuracy (Table 3, per region language labelled): "
        f"{_metric_text(accuracy['region'])}\n"
        f"region_accuracy (Table 3, per place language labelled): "
        f"{_metric_text(accuracy['places'])}\n"
        f"region_accuracy over all nodes of each region: {_metric_text(accuracy['all_nodes'])}"
        f"\nregions scored uniform (wrong map, paper 5.8): {accuracy['inaccurate']} of "
        f"{accuracy['regions']} ({accuracy['misplaced']} misplaced, "
        f"{accuracy['duplicated']} duplicated by a missed loop closure)"
    )


def _metric_text(value: float | dict) -> str:
    if isinstance(value, dict):
        return ", ".join(f"{k} {v:.3g}" for k, v in value.items()) or "none"
    return f"{value:.3f}"


def describe(entry: GroundingEntry) -> str:
    """One groundings entry in words: when said and applied, and where."""
    line = f"{entry['text']!r} said at node {entry['said_at_node']}: "
    if entry["applied_at_node"] is None:
        line += "still waiting"
    else:
        line += (
            f"applied at node {entry['applied_at_node']}, likeliest figure node "
            f"{entry['likeliest_figure_node']} (region {entry['figure_region']})"
        )
    if "meant_region" in entry:
        first = entry["meant_region_first_node"]
        line += (
            f"; meant {entry['meant_region']}, first reached at node "
            f"{'never' if first is None else first}"
        )
        if "share_in_meant_region" in entry:
            line += f", {entry['share_in_meant_region']:.0%} of the update there"
    return line


def _replay(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from core.config import EngineConfig
    from core.evaluation.replay import replay
    from core.tours.samples import resolve_tour

    path = resolve_tour(args.tour)
    config = EngineConfig(particles=args.particles, seed=args.seed)
    config = config.for_mode("baseline" if args.baseline else args.mode)
    tqdm.monitor_interval = 0  # no monitor thread: the replay may fork its node worker
    with tqdm(
        total=100,
        desc=f"replay {args.tour}",
        unit="%",
        bar_format=("{l_bar}{bar}| {n:.0f}% [{elapsed}<{remaining}]"),
    ) as bar:
        result = replay(
            path, config, progress=lambda f: bar.update(100 * f - bar.n), name=args.tour
        )
    print(format_result(result))
    if args.out:
        Path(args.out).write_text(json.dumps(result.to_dict(), indent=1) + "\n")
        print(f"wrote {args.out}")
    if args.plot:
        from app.plots import plot_map

        print(f"wrote {plot_map(result, Path(args.plot))}")
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register this group's subcommands."""
    run = commands.add_parser("replay", help="map a tour with the particle filter")
    run.add_argument("tour", help="path or sample tour name")
    run.add_argument("--particles", type=int, default=10)
    run.add_argument("--seed", type=int, default=0)
    modes = run.add_mutually_exclusive_group()
    modes.add_argument(
        "--mode",
        choices=("semantic", "labels", "baseline"),  # core.config.MODES, imported late
        default="semantic",
        help="semantic: language labels the map and proposes edges; labels: language only "
        "labels it, allocentric descriptions included; baseline: egocentric labels only",
    )
    modes.add_argument(
        "--baseline", action="store_true", help="the paper's baseline (same as --mode baseline)"
    )
    run.add_argument("--out", help="write the result JSON here")
    run.add_argument("--plot", help="draw the top particle (PNG) here")
    run.set_defaults(run=_replay)

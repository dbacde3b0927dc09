"""The Markdown report of ``semantic-maps bench``: the paper's Tables 2-4 beside ours.

Every number comes from ``bench.json`` (means over seeds, ``± std``) and the per-node
lists of the runs; the paper's values are quoted beside the sample tour that mirrors
the paper's dataset. Figures are PNGs in ``bench/`` next to the report. The sections
live beside this module: ``tables`` (and the paper's numbers in ``paper``), ``real_logs``,
``comparison`` and ``figures``; this one assembles them and describes the machine.
"""

from __future__ import annotations

import json
from pathlib import Path

from app.bench.accuracy import accuracy_section, descriptions_section, grounding_section
from app.bench.comparison import not_better_section
from app.bench.figures import figures_section, latency_figure
from app.bench.real_logs import real_logs_section
from app.bench.tables import (
    delay_section,
    path_section,
    relation_section,
    speed_section,
    topology_section,
)


def _calibration_line(run: dict) -> list[str]:
    """How fast this driver machine was before and after the jobs (``app.bench.calibration``);
    none in a bench.json written before it was measured."""
    speed = run.get("calibration_ms")
    if not speed:
        return []
    when = "; ".join(
        f"{moment} the jobs Python {ms['python_ms']:.1f}, numpy calls {ms['numpy_calls_ms']:.1f}, "
        f"bulk numpy {ms['bulk_ms']:.1f}"
        for moment, ms in speed.items()
    )
    return [
        f"- machine speed (fixed workloads, `app/bench/calibration.py`, ms): {when}; compare "
        "reports of different days by these"
    ]


def machine_section(bench: dict) -> list[str]:
    """Where and how the benchmark ran, with the effective engine config."""
    machine, run = bench["machine"], bench["bench"]
    versions = ", ".join(f"{k} {v}" for k, v in machine["versions"].items())
    config = bench["config"]
    return [
        "## Machine and configuration",
        "",
        f"- {machine['platform']}, {machine['cpu_count']} CPUs, Python {machine['python']}, "
        f"run {machine['date']}; {machine['workers']} jobs at a time "
        f"({run.get('executor', 'process pool')})",
        f"- {versions}",
        *_calibration_line(run),
        f"- {'quick' if run['quick'] else 'full'} run: {run['particles']} particles, "
        f"seeds 0..{run['seeds'] - 1}, {run['elapsed_s']:.0f} s in all; messages per tour "
        f"(None = whole tour): {run['tour_messages']}",
        "- effective engine config of the semantic run (labels only turns "
        "`proposals.semantic` off; the baseline also `labels.allocentric`):",
        "",
        "```json",
        _json(config),
        "```",
        "",
    ]


def scaling_section(bench: dict) -> list[str]:
    """Per tour, the semantic replay speed at each particle count of ``--scaling`` and the
    largest count that keeps up with real time (seed 0)."""
    scaling = bench.get("scaling")
    if not scaling:
        return []
    counts = bench["bench"]["scaling_particles"]
    lines = [
        "## Particles that keep up with real time",
        "",
        "Semantic mode, seed 0: replay speed (tour duration / wall time) and mean node "
        "latency at each particle count, and the largest count with speed >= 1.",
        "",
        "| tour | " + " | ".join(f"{n} particles" for n in counts) + " | largest real time |",
        "|---|" + "---|" * (len(counts) + 1),
    ]
    for tour, block in scaling.items():
        cells = [
            f"{block['counts'][str(n)]['replay_speed']:.1f}x, "
            f"{block['counts'][str(n)]['node_latency_ms']['mean']:.0f} ms"
            if str(n) in block["counts"]
            else "-"
            for n in counts
        ]
        lines.append(f"| {tour} | " + " | ".join(cells) + f" | {block['largest_real_time']} |")
    return [*lines, ""]


def _json(value: dict) -> str:
    return json.dumps(value, indent=1)


def write_report(bench: dict, runs: list[dict], path: Path) -> Path:
    """Write the Markdown report to ``path`` and its latency figure to ``bench/``."""
    folder = Path(path).parent
    latency_png = latency_figure(runs, folder / "bench" / "latency.png")
    tours = bench["tours"]
    lines = [
        "# Benchmarks",
        "",
        "Written by `semantic-maps bench`; do not edit by hand. "
        "Numbers are means ± std over seeds. Two jobs ran at once on the machine below, "
        "so timings include that contention. Every tour is replayed three ways: *baseline* "
        "(egocentric labels only, no language-proposed edges: paper 5.1.1), *labels only* "
        "(all language into the labels, allocentric descriptions included, but no "
        "language-proposed edges: paper 6.2) and *semantic* (language labels the map and "
        "proposes edges: the paper's SG).",
        "",
        *(
            [
                "**Quick run**: few particles, one seed and tour prefixes (see the machine "
                "section); not comparable with the paper's numbers.",
                "",
            ]
            if bench["bench"]["quick"]
            else []
        ),
        *speed_section(tours),
        *scaling_section(bench),
        *delay_section(tours),
        *accuracy_section(tours),
        *grounding_section(tours),
        *descriptions_section(runs),
        *path_section(tours),
        *topology_section(tours),
        *relation_section(tours),
        *real_logs_section(tours, runs, folder),
        *not_better_section(tours),
        *figures_section(runs, latency_png, folder),
        *machine_section(bench),
    ]
    Path(path).write_text("\n".join(lines), encoding="utf-8")
    return Path(path)

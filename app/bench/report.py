"""The Markdown report of ``semantic-maps bench``: the paper's Tables 2-4 beside ours.

Every number comes from ``bench.json`` (means over seeds, ``± std``) and the per-node
lists of the runs; the paper's values are quoted beside the sample tour that mirrors
the paper's dataset. Figures are PNGs in ``bench/`` next to the report.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

# Sample tour -> (paper dataset, mean delay s, std s); Table 2.
PAPER_DELAY_S = {
    "offices": ("MIT 32-36-38", 0.532, 3.138),
    "corridors": ("Killian Court", 0.682, 2.726),
    "killian_court": ("Killian Court", 0.682, 2.726),
    "campus_large": ("Indoor/Outdoor Large", 2.186, 4.670),
}
# Sample tour -> region type -> (baseline %, SG %); Table 3 (None: not reported).
PAPER_ACCURACY = {
    "campus_large": {
        "cafeteria": (20, 36),
        "entrance": (43, 46),
        "elevator_lobby": (46, 46),
        "hallway": (8, 8),
        "lobby": (8, 13),
        "amphitheater": (25, 53),
        "courtyard": (12, 47),
        "gym": (33, 48),
    },
    "corridors": {
        "cafeteria": (23, 45),
        "entrance": (12, 47),
        "elevator_lobby": (49, 49),
        "hallway": (18, 19),
        "lobby": (34, 47),
        "lab": (0, 47),
    },
    "offices": {
        "elevator_lobby": (None, 34),
        "hallway": (None, 36),
        "lobby": (None, 29),
        "lab": (None, 42),
        "office": (None, 53),
        "conference_room": (None, 51),
    },
    "stata_floor8": {
        "elevator_lobby": (None, 40),
        "hallway": (None, 30),
        "lobby": (None, 21),
        "lab": (None, 37),
        "office": (None, 56),
        "conference_room": (None, 56),
    },
}
# Sample tour -> (paper experiment, baseline m, SG m); Table 4.
PAPER_PATH_M = {
    "stata_floor1": ("Small Indoor/Outdoor", 41.59, 23.50),
    "stata_floor1_allocentric": ("Small Indoor/Outdoor", 41.59, 23.50),
    "campus_large": ("Large Indoor/Outdoor", 68.14, 35.52),
    "corridors": ("Killian Court", 63.08, 40.76),
    "killian_court": ("Killian Court", 63.08, 40.76),
}
PAPER_TOPOLOGY_MASS = {"stata_floor1": 0.927, "campus_large": 0.935}  # sections 5.1.2, 5.2
# Kümmerle et al. 2009, ACES, translational relation error (m).
KUMMERLE_ACES_M = {"graph mapping": 0.044, "RBPF": 0.060, "scan matching": 0.173}
SPEED_TARGET = 100.0


def pm(stats: dict | None, scale: float = 1.0, digits: int = 2) -> str:
    """``mean ± std`` of a spread, or an en dash when the metric is absent."""
    if not stats or "mean" not in stats:
        return "–"
    return f"{stats['mean'] * scale:.{digits}f} ± {stats['std'] * scale:.{digits}f}"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def machine_section(bench: dict) -> list[str]:
    machine, run = bench["machine"], bench["bench"]
    versions = ", ".join(f"{k} {v}" for k, v in machine["versions"].items())
    config = bench["config"]
    return [
        "## Machine and configuration",
        "",
        f"- {machine['platform']}, {machine['cpu_count']} CPUs, Python {machine['python']}, "
        f"run {machine['date']}; {machine['workers']} jobs at a time",
        f"- {versions}",
        f"- {'quick' if run['quick'] else 'full'} run: {run['particles']} particles, "
        f"seeds 0..{run['seeds'] - 1}, {run['elapsed_s']:.0f} s in all; messages per tour "
        f"(None = whole tour): {run['tour_messages']}",
        "- effective engine config (semantic; baseline turns semantic proposals off):",
        "",
        "```json",
        _json(config),
        "```",
        "",
    ]


def _json(value: dict) -> str:
    import json

    return json.dumps(value, indent=1)


def speed_section(tours: dict) -> list[str]:
    rows = []
    for tour, block in tours.items():
        for mode in ("semantic", "baseline"):
            timing = block[mode]["timing"]
            speed = timing["replay_speed"]["mean"]
            rows.append(
                [
                    tour,
                    mode,
                    f"{timing['tour_duration_s']['mean']:.0f}",
                    pm(timing["wall_s"], digits=1),
                    pm(timing["replay_speed"], digits=1),
                    "yes" if speed >= SPEED_TARGET else "**no**",
                ]
            )
    return [
        "## Replay speed",
        "",
        f"Replay speed = tour duration / replay wall time; target ≥ {SPEED_TARGET:.0f}×.",
        "",
        *table(["tour", "mode", "tour s", "wall s", "speed ×", "≥ target"], rows),
        "",
    ]


def delay_section(tours: dict) -> list[str]:
    rows = []
    for tour, block in tours.items():
        latency = block["semantic"]["timing"]["node_latency_ms"]
        delay = block["semantic"]["timing"]["node_delay_s"]
        paper = PAPER_DELAY_S.get(tour)
        rows.append(
            [
                tour,
                *(
                    pm(latency.get(key), digits=1)
                    for key in ("mean", "std", "p50", "p95", "p99", "max")
                ),
                " / ".join(f"{delay[key]['mean']:.3f}" for key in ("mean", "std", "max")),
                pm(block["baseline"]["timing"]["node_latency_ms"].get("mean"), digits=1),
                f"{paper[1]:.3f} / {paper[2]:.3f} ({paper[0]})" if paper else "–",
            ]
        )
    return [
        "## Table 2: node delay (semantic mode)",
        "",
        "Per-node processing time in ms (each statistic's mean ± std over seeds), and the "
        "delay a node would see if the tour were fed in real time (due → in the map, "
        "queued behind its predecessor) in s, beside the paper's Table 2 (mean / std s).",
        "",
        *table(
            [
                "tour",
                "mean ms",
                "std ms",
                "p50 ms",
                "p95 ms",
                "p99 ms",
                "max ms",
                "real-time delay s mean / std / max",
                "baseline mean ms",
                "paper mean / std s",
            ],
            rows,
        ),
        "",
    ]


def accuracy_section(tours: dict) -> list[str]:
    rows = []
    for tour, block in tours.items():
        ours = {
            mode: block[mode]["metrics"].get("semantic_accuracy", {})
            for mode in ("baseline", "semantic")
        }
        paper = PAPER_ACCURACY.get(tour, {})
        for kind in sorted(set(ours["baseline"]) | set(ours["semantic"])):
            base, sg = paper.get(kind, (None, None))
            rows.append(
                [
                    tour,
                    kind,
                    pm(ours["baseline"].get(kind), 100, 0),
                    pm(ours["semantic"].get(kind), 100, 0),
                    "–" if base is None else f"{base}%",
                    "–" if sg is None else f"{sg}%",
                ]
            )
    return [
        "## Table 3: semantic accuracy per region type (%)",
        "",
        "Cosine similarity of the one-hot true label and the node's label distribution, "
        "over nodes language contributed to (paper values where the tour mirrors a paper "
        "dataset and the type exists there).",
        "",
        *table(["tour", "type", "baseline", "semantic", "paper baseline", "paper SG"], rows),
        "",
    ]


def grounding_section(tours: dict) -> list[str]:
    keys = (
        "descriptions",
        "applied",
        "correct",
        "anticipatory",
        "anticipatory_applied_after_visit",
        "mean_share_in_meant_region",
    )
    rows = [
        [
            tour,
            *(pm(block["semantic"]["metrics"]["allocentric"].get(key), digits=2) for key in keys),
        ]
        for tour, block in tours.items()
        if "allocentric" in block["semantic"]["metrics"]
    ]
    return [
        "## Allocentric descriptions (semantic mode)",
        "",
        "Per tour, counts over the top particle's allocentric descriptions (see "
        "`replay --out` groundings): applied at all, likeliest figure node in the region "
        "the guide meant, anticipatory ones, those applied only once the meant region had "
        "a node, and the mean share of Δα written into the meant region.",
        "",
        *table(
            [
                "tour",
                "descriptions",
                "applied",
                "correct region",
                "anticipatory",
                "applied after visit",
                "share in meant region",
            ],
            rows,
        ),
        "",
    ]


def path_section(tours: dict) -> list[str]:
    rows = []
    for tour, block in tours.items():
        metrics = {mode: block[mode]["metrics"] for mode in ("baseline", "semantic")}
        if "mean_path_length_m" not in metrics["semantic"]:
            continue
        paper = PAPER_PATH_M.get(tour)
        rows.append(
            [
                tour,
                pm(metrics["baseline"].get("mean_path_length_m")),
                pm(metrics["semantic"]["mean_path_length_m"]),
                pm(metrics["semantic"]["true_mean_path_length_m"]),
                f"{paper[1]:.2f} / {paper[2]:.2f} ({paper[0]})" if paper else "–",
            ]
        )
    return [
        "## Table 4: mean optimal path length (m)",
        "",
        "Mean shortest path over 1,000 random node pairs of the top particle's topology; "
        "ground truth joins true revisits.",
        "",
        *table(["tour", "baseline", "semantic", "ground truth", "paper baseline / SG"], rows),
        "",
    ]


def topology_section(tours: dict) -> list[str]:
    rows = []
    for tour, block in tours.items():
        metrics = {mode: block[mode]["metrics"] for mode in ("baseline", "semantic")}
        if "topology_mass" not in metrics["semantic"]:
            continue
        paper = PAPER_TOPOLOGY_MASS.get(tour)
        rows.append(
            [
                tour,
                *(
                    pm(metrics[mode].get("topology_mass"), 100, 1)
                    for mode in ("baseline", "semantic")
                ),
                f"{paper * 100:.1f}" if paper else "–",
                *(pm(metrics[mode].get("ate_rmse_m")) for mode in ("baseline", "semantic")),
            ]
        )
    return [
        "## Topology mass and metric error",
        "",
        *table(
            [
                "tour",
                "topology mass baseline %",
                "semantic %",
                "paper %",
                "ATE RMSE baseline m",
                "semantic m",
            ],
            rows,
        ),
        "",
    ]


def relation_section(tours: dict) -> list[str]:
    rows = []
    for tour, block in tours.items():
        for mode in ("baseline", "semantic"):
            error = block[mode]["metrics"].get("relation_error")
            if error:
                rows.append(
                    [
                        tour,
                        mode,
                        pm(error.get("trans_mean_m"), digits=3),
                        pm(error.get("trans_std_m"), digits=3),
                        pm(error.get("rot_mean_deg"), digits=2),
                        pm(error.get("rot_std_deg"), digits=2),
                        f"{error['relations_used']['mean']:.0f}",
                    ]
                )
    quoted = ", ".join(f"{name} {value:.3f} m" for name, value in KUMMERLE_ACES_M.items())
    return [
        "## Relation error (Kümmerle et al. 2009)",
        "",
        f"Kümmerle et al. 2009 on ACES, translational: {quoted}.",
        "",
        *table(
            [
                "tour",
                "mode",
                "trans mean m",
                "trans std m",
                "rot mean deg",
                "rot std deg",
                "relations",
            ],
            rows,
        ),
        "",
    ]


def figures_section(runs: list[dict], latency_png: Path, folder: Path) -> list[str]:
    lines = [
        "## Figures",
        "",
        f"![node latency]({_rel(latency_png, folder)})",
        "",
        "Maps of seed 0, baseline left, semantic right (Figure 9 style):",
        "",
    ]
    for run in runs:
        if run["figure"]:
            lines += [
                f"### {run['tour']}",
                "",
                f"![{run['tour']}]({_rel(run['figure'], folder)})",
                "",
            ]
    return lines


def _rel(path: Path | str, folder: Path) -> str:
    return Path(os.path.relpath(path, folder)).as_posix()


# metric -> which way is better; "truth": closer to the true mean path length.
BETTER = {
    "topology_mass": "higher",
    "ate_rmse_m": "lower",
    "semantic_accuracy": "higher",
    "mean_path_length_m": "truth",
    "relation_error.trans_mean_m": "lower",
    "relation_error.rot_mean_deg": "lower",
}


def not_better(tours: dict) -> list[str]:
    """Every (tour, metric) where the semantic mean is not better than the baseline's."""
    found = []
    for tour, block in tours.items():
        sem, base = block["semantic"]["metrics"], block["baseline"]["metrics"]
        for name, s, b in _paired(sem, base):
            way = BETTER[name.split("[")[0]]
            if way == "truth":
                true = sem["true_mean_path_length_m"]["mean"]
                s, b = -abs(s - true), -abs(b - true)
            elif way == "lower":
                s, b = -s, -b
            if s <= b:
                found.append(
                    f"{tour}: {name} semantic {'equal to' if s == b else 'worse than'} baseline"
                )
    return found


def _paired(sem: dict, base: dict):
    """(metric name, semantic mean, baseline mean) for the metrics with a direction."""
    for key in ("topology_mass", "ate_rmse_m", "mean_path_length_m"):
        if key in sem and key in base:
            yield key, sem[key]["mean"], base[key]["mean"]
    for kind in sorted(
        set(sem.get("semantic_accuracy", {})) & set(base.get("semantic_accuracy", {}))
    ):
        yield (
            f"semantic_accuracy[{kind}]",
            sem["semantic_accuracy"][kind]["mean"],
            base["semantic_accuracy"][kind]["mean"],
        )
    for key in ("trans_mean_m", "rot_mean_deg"):
        s, b = sem.get("relation_error", {}).get(key), base.get("relation_error", {}).get(key)
        if s and b:
            yield f"relation_error.{key}", s["mean"], b["mean"]


def not_better_section(tours: dict) -> list[str]:
    found = not_better(tours)
    lines = [
        "## Where semantic is not better than baseline",
        "",
        "Compared on means over seeds (topology mass and accuracy: higher is better; ATE "
        "and relation error: lower; path length: closer to ground truth).",
    ]
    return lines + [""] + ([f"- {line}" for line in found] or ["- nowhere"]) + [""]


def latency_figure(runs: list[dict], path: Path) -> Path:
    """Histogram of per-node latency (all tours) and its CDF per tour, semantic vs baseline."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    figure = Figure(figsize=(13, 5), dpi=110)
    histogram, cdf = figure.subplots(1, 2)
    pooled = {
        mode: np.concatenate([run[mode]["node_latencies_ms"] for run in runs] or [[]])
        for mode in ("semantic", "baseline")
    }
    top = max(max((v.max() for v in pooled.values() if len(v)), default=1.0), 1.0)
    bins = np.geomspace(0.1, top * 1.1, 50)
    for mode, values in pooled.items():
        histogram.hist(np.clip(values, 0.1, None), bins=bins, histtype="step", label=mode)
    histogram.set(
        xscale="log",
        xlabel="node latency (ms)",
        ylabel="nodes",
        title="per-node latency, all tours and seeds",
    )
    histogram.legend()
    for k, tour in enumerate(sorted({run["tour"] for run in runs})):
        for mode, style in (("semantic", "-"), ("baseline", ":")):
            values = np.sort(
                np.concatenate(
                    [run[mode]["node_latencies_ms"] for run in runs if run["tour"] == tour]
                )
            )
            if len(values):
                cdf.plot(
                    values,
                    np.arange(1, len(values) + 1) / len(values),
                    style,
                    color=f"C{k}",
                    label=f"{tour} ({mode})",
                )
    cdf.set(
        xscale="log",
        xlabel="node latency (ms)",
        ylabel="fraction of nodes",
        title="latency CDF per tour",
    )
    cdf.legend(fontsize=7)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(path)
    return path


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
        "so timings include that contention.",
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
        *delay_section(tours),
        *accuracy_section(tours),
        *grounding_section(tours),
        *path_section(tours),
        *topology_section(tours),
        *relation_section(tours),
        *not_better_section(tours),
        *figures_section(runs, latency_png, folder),
        *machine_section(bench),
    ]
    Path(path).write_text("\n".join(lines), encoding="utf-8")
    return Path(path)

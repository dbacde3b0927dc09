"""The bench report's tables: speed, Table 2 delay, Table 4 path length, topology mass
and ATE, relation error (Table 3 and the allocentric descriptions: ``app.bench.accuracy``).

Each section is a list of Markdown lines built from the ``tours`` block of bench.json
(means over seeds, ``± std``), with the paper's numbers (``app.bench.paper``) beside ours,
for the three runs: baseline, labels only, semantic (``RUNS``).
"""

from __future__ import annotations

from app.bench.paper import KUMMERLE_ACES_M, PAPER_DELAY_S, PAPER_PATH_M, PAPER_TOPOLOGY_MASS

SPEED_TARGET = 100.0  # ours, not the paper's: replay at least 100x real time
RUNS = ("baseline", "labels", "semantic")  # the three runs, as the tables order them
RUN_NAMES = {"baseline": "baseline", "labels": "labels only", "semantic": "semantic"}


def pm(stats: dict | None, scale: float = 1.0, digits: int = 2) -> str:
    """``mean ± std`` of a spread, or an en dash when the metric is absent."""
    if not stats or "mean" not in stats:
        return "–"
    return f"{stats['mean'] * scale:.{digits}f} ± {stats['std'] * scale:.{digits}f}"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    """A Markdown table, one line per row."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def speed_section(tours: dict) -> list[str]:
    """Replay speed per tour and mode, against SPEED_TARGET."""
    rows = []
    for tour, block in tours.items():
        for mode in RUNS:
            timing = block[mode]["timing"]
            speed = timing["replay_speed"]["mean"]
            rows.append(
                [
                    tour,
                    RUN_NAMES[mode],
                    f"{timing['tour_duration_s']['mean']:.0f}",
                    pm(timing["wall_s"], digits=1),
                    pm(timing["replay_speed"], digits=1),
                    "yes" if speed >= SPEED_TARGET else "**no**",
                ]
            )
    return [
        "## Replay speed",
        "",
        f"Replay speed = tour duration / replay wall time; target ≥ {SPEED_TARGET:.0f}×. "
        "Each job replays in one process, its nodes built in-process, while the other jobs "
        "run beside it; `semantic-maps replay` and `python -m tests.benchmarks.speed` build "
        "them in a worker process beside the particles (two cores for one replay).",
        "",
        *table(["tour", "mode", "tour s", "wall s", "speed ×", "≥ target"], rows),
        "",
    ]


def delay_section(tours: dict) -> list[str]:
    """Table 2: per-node latency and real-time delay (semantic mode)."""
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


def path_section(tours: dict) -> list[str]:
    """Table 4: mean optimal path length, both modes and ground truth."""
    rows = []
    for tour, block in tours.items():
        metrics = {mode: block[mode]["metrics"] for mode in RUNS}
        if "mean_path_length_m" not in metrics["semantic"]:
            continue
        paper = PAPER_PATH_M.get(tour)
        rows.append(
            [
                tour,
                *(pm(metrics[mode].get("mean_path_length_m")) for mode in RUNS),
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
        *table(
            ["tour", *RUN_NAMES.values(), "ground truth", "paper baseline / SG"],
            rows,
        ),
        "",
    ]


def topology_section(tours: dict) -> list[str]:
    """Topology mass and ATE RMSE, both modes."""
    rows = []
    for tour, block in tours.items():
        metrics = {mode: block[mode]["metrics"] for mode in RUNS}
        if "topology_mass" not in metrics["semantic"]:
            continue
        paper = PAPER_TOPOLOGY_MASS.get(tour)
        rows.append(
            [
                tour,
                *(pm(metrics[mode].get("topology_mass"), 100, 1) for mode in RUNS),
                f"{paper * 100:.1f}" if paper else "–",
                *(pm(metrics[mode].get("ate_rmse_m")) for mode in RUNS),
            ]
        )
    return [
        "## Topology mass and metric error",
        "",
        *table(
            [
                "tour",
                *(f"topology mass {name} %" for name in RUN_NAMES.values()),
                "paper %",
                *(f"ATE RMSE {name} m" for name in RUN_NAMES.values()),
            ],
            rows,
        ),
        "",
    ]


def relation_section(tours: dict) -> list[str]:
    """Relation error on tours with true relations (ACES)."""
    rows = []
    for tour, block in tours.items():
        for mode in RUNS:
            error = block[mode]["metrics"].get("relation_error")
            if error:
                rows.append(
                    [
                        tour,
                        RUN_NAMES[mode],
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

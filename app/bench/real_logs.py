"""The bench report's "Real logs" section: the engine on real robot logs, against references.

Per real log (``REAL_LOGS`` present in the run) and mode: ATE of the top particle's nodes
against the reference trajectory (a corrected log, itself a SLAM result), the Kümmerle
relation error where Freiburg relations exist (ACES), the accepted loop closures and how
many disagree with the reference, node latency, then the side-by-side maps of seed 0 and
the published figures of Kümmerle et al. 2009 for the same logs.
"""

from __future__ import annotations

from pathlib import Path

from app.bench.figures import image_lines
from app.bench.paper import KUMMERLE_M, KUMMERLE_METHODS, REAL_LOGS
from app.bench.tables import pm, table

MODES = ("semantic", "baseline")


def _closures(metrics: dict) -> tuple[str, str]:
    """(accepted loop closures, disagreeing / checked) as mean ± std text; with the count
    of false measurements among them when the run recorded it."""
    check = metrics.get("loop_closures", {})
    disagree = (
        f"{pm(check['disagree'], digits=1)} of {pm(check['checked'], digits=1)}"
        if "checked" in check
        else "no reference"
    )
    if "checked" in check and "disagree_measured" in check:
        disagree += f" ({pm(check['disagree_measured'], digits=1)} measured off)"
    return pm(check.get("accepted"), digits=1), disagree


def _row(tour: str, mode: str, block: dict) -> list[str]:
    metrics, latency = block["metrics"], block["timing"]["node_latency_ms"]
    accepted, disagree = _closures(metrics)
    relation = metrics.get("relation_error", {}).get("trans_mean_m")
    paper = KUMMERLE_M.get(tour)
    return [
        tour,
        mode,
        pm(metrics.get("ate_rmse_m"), digits=3),
        pm(relation, digits=3),
        accepted,
        disagree,
        pm(latency.get("mean"), digits=1),
        pm(latency.get("p99"), digits=1),
        " / ".join(f"{paper[method]:.3f}" for method in KUMMERLE_METHODS) if paper else "–",
    ]


def real_logs_section(tours: dict, runs: list[dict], folder: Path) -> list[str]:
    """The section's lines: the table, then each real log's side-by-side map."""
    present = [tour for tour in REAL_LOGS if tour in tours]
    rows = [_row(tour, mode, tours[tour][mode]) for tour in present for mode in MODES]
    lines = [
        "## Real logs",
        "",
        "Real robot logs. ATE: the top particle's nodes against the reference trajectory "
        "(intel, mit_csail: the Radish corrected logs, which are themselves SLAM results, "
        "not surveyed truth; each node at its first scan with a reference pose, rigidly "
        "aligned). Relation error: Kümmerle et al. 2009's mean translational error on the "
        "Freiburg relations (ACES only). A loop closure disagrees when the estimate's "
        "relative pose of its two nodes is off the reference's by more than 0.5 m or 5°; "
        '"measured off" counts those whose matched relative pose itself is that far off. '
        "Latency per node in ms. Kümmerle et al. 2009 published the mean translational "
        "relation error (m) of scan matching / RBPF (GMapping) / graph mapping on each log.",
        "",
        *table(
            [
                "log",
                "mode",
                "ATE m",
                "relation error m",
                "loop closures",
                "disagree of checked",
                "latency mean ms",
                "latency p99 ms",
                "Kümmerle SM / RBPF / graph m",
            ],
            rows,
        ),
        "",
    ]
    for tour in present:
        lines += image_lines(tour, runs, folder)
    return lines

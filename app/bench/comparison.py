"""Where one run is not better than another, metric by metric, for the pairs that isolate
what language does: semantic against labels only (language-proposed edges), labels only
against baseline (allocentric labels), and semantic against baseline (both).

Compared on means over seeds, each metric in its own direction (``BETTER``); semantic
accuracy is Table 3's per-region figure (``region_accuracy.region``), for the region
types both runs of a pair scored.
"""

from __future__ import annotations

from collections.abc import Iterator

# metric -> which way is better; "truth": closer to the true mean path length.
BETTER = {
    "topology_mass": "higher",
    "ate_rmse_m": "lower",
    "region_accuracy": "higher",
    "mean_path_length_m": "truth",
    "relation_error.trans_mean_m": "lower",
    "relation_error.rot_mean_deg": "lower",
}
# (run, the run it is compared with, what the difference measures)
PAIRS = (
    ("semantic", "labels", "language-proposed edges"),
    ("labels", "baseline", "allocentric labels"),
    ("semantic", "baseline", "both"),
)
NAMES = {"baseline": "baseline", "labels": "labels only", "semantic": "semantic"}


def not_better(tours: dict, run: str = "semantic", other: str = "baseline") -> list[str]:
    """Every (tour, metric) where ``run``'s mean is not better than ``other``'s."""
    found = []
    for tour, block in tours.items():
        if run not in block or other not in block:
            continue
        mine, theirs = block[run]["metrics"], block[other]["metrics"]
        for name, s, b in _paired(mine, theirs):
            way = BETTER[name.split("[")[0]]
            if way == "truth":
                true = mine["true_mean_path_length_m"]["mean"]
                s, b = -abs(s - true), -abs(b - true)
            elif way == "lower":
                s, b = -s, -b
            if s <= b:
                found.append(
                    f"{tour}: {name} {NAMES[run]} "
                    f"{'equal to' if s == b else 'worse than'} {NAMES[other]}"
                )
    return found


def _paired(mine: dict, theirs: dict) -> Iterator[tuple[str, float, float]]:
    """(metric name, this run's mean, the other's) for the metrics with a direction."""
    for key in ("topology_mass", "ate_rmse_m", "mean_path_length_m"):
        if key in mine and key in theirs:
            yield key, mine[key]["mean"], theirs[key]["mean"]
    ours = mine.get("region_accuracy", {}).get("region", {})
    other = theirs.get("region_accuracy", {}).get("region", {})
    for kind in sorted(set(ours) & set(other)):
        yield f"region_accuracy[{kind}]", ours[kind]["mean"], other[kind]["mean"]
    for key in ("trans_mean_m", "rot_mean_deg"):
        s, b = mine.get("relation_error", {}).get(key), theirs.get("relation_error", {}).get(key)
        if s and b:
            yield f"relation_error.{key}", s["mean"], b["mean"]


def not_better_section(tours: dict) -> list[str]:
    """The report's lists of ``not_better`` findings, one per pair ("nowhere" if none)."""
    lines = [
        "## Where a run is not better than the one it adds to",
        "",
        "Compared on means over seeds (topology mass and accuracy: higher is better; ATE "
        "and relation error: lower; path length: closer to ground truth). Accuracy is the "
        "per-region figure of Table 3.",
        "",
    ]
    for run, other, effect in PAIRS:
        found = not_better(tours, run, other)
        lines += [
            f"### {NAMES[run]} against {NAMES[other]} ({effect})",
            "",
            *([f"- {line}" for line in found] or ["- nowhere"]),
            "",
        ]
    return lines

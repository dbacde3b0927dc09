"""Where the semantic mode is not better than the baseline, metric by metric.

Compared on means over seeds, each metric in its own direction (``BETTER``).
"""

from __future__ import annotations

from collections.abc import Iterator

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


def _paired(sem: dict, base: dict) -> Iterator[tuple[str, float, float]]:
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
    """The report's list of ``not_better`` findings ("nowhere" when there are none)."""
    found = not_better(tours)
    lines = [
        "## Where semantic is not better than baseline",
        "",
        "Compared on means over seeds (topology mass and accuracy: higher is better; ATE "
        "and relation error: lower; path length: closer to ground truth).",
    ]
    return lines + [""] + ([f"- {line}" for line in found] or ["- nowhere"]) + [""]

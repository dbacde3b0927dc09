"""The bench report's figures: the latency histogram and CDF, and the per-tour maps.

PNGs go to ``bench/`` next to the report; the report links them by relative path.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from app.bench.paper import REAL_LOGS


def figures_section(runs: list[dict], latency_png: Path, folder: Path) -> list[str]:
    """The latency figure, then each simulated tour's side-by-side map (seed 0 runs); the
    real logs' maps are in their own section (``app.bench.real_logs``)."""
    lines = [
        "## Figures",
        "",
        f"![node latency]({_rel(latency_png, folder)})",
        "",
        "Maps of seed 0, baseline left, semantic right (Figure 9 style):",
        "",
    ]
    for tour in sorted({run["tour"] for run in runs} - set(REAL_LOGS)):
        lines += image_lines(tour, runs, folder)
    return lines


def image_lines(tour: str, runs: list[dict], folder: Path) -> list[str]:
    """A heading and the side-by-side map of the tour's seed 0 run (nothing without one)."""
    lines = []
    for run in runs:
        if run["tour"] == tour and run["figure"]:
            lines += [f"### {tour}", "", f"![{tour}]({_rel(run['figure'], folder)})", ""]
    return lines


def _rel(path: Path | str, folder: Path) -> str:
    return Path(os.path.relpath(path, folder)).as_posix()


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

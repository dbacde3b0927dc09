"""Pictures of a replay's top particle, in the style of the paper's Figure 9.

One map panel shows the occupancy grid built from the top particle's node poses and the
nodes' local maps, the topology (temporal edges grey, metric loop closures blue, semantic
loop closures green), the nodes coloured by their likeliest label, and, when the tour has
true poses, the ground-truth path dashed, moved into the estimate's frame by the rigid
alignment of the true node positions onto the estimated ones.

matplotlib is imported inside the functions (Agg backend) so importing this module, or the
CLI that uses it, stays cheap.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from core.evaluation.metrics import path_in_estimate
from core.mapping.occupancy import OCCUPIED, UNKNOWN, occupancy_grid

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from core.evaluation.replay import ReplayResult

FIGURE_SIZE_IN = 8.0
DPI = 120
EDGE_STYLES = {  # kind: (colour, line width, legend text)
    "temporal": ("0.55", 0.8, "temporal edge"),
    "metric": ("tab:blue", 1.6, "metric loop closure"),
    "semantic": ("tab:green", 1.8, "semantic loop closure"),
}
TRUE_PATH_COLOUR = "tab:red"
UNLABELLED_COLOUR = "0.45"
# Distinct hues first, so the few labels of a tour never share a colour.
LABEL_PALETTE = (
    "tab:orange",
    "tab:purple",
    "tab:cyan",
    "tab:pink",
    "tab:olive",
    "tab:brown",
    "gold",
    "magenta",
    "navy",
    "teal",
    "crimson",
    "lime",
    "sienna",
    "orchid",
    "darkkhaki",
    "slateblue",
)


def label_colours(labels: Iterable[str]) -> dict[str, str]:
    """One palette colour per label, in sorted order, so every plot of a tour agrees."""
    return {
        label: LABEL_PALETTE[k % len(LABEL_PALETTE)] for k, label in enumerate(sorted(set(labels)))
    }


def true_path_in_estimate(result: ReplayResult) -> np.ndarray:
    """The true path (m, 2) in the top particle's world frame; empty without true poses."""
    truth = result.truth
    if not truth.has_poses:
        return np.zeros((0, 2))
    return path_in_estimate(truth.true_path_xy, truth.node_xy, result.snapshot.top.poses()[:, :2])


def _draw_grid(ax: Axes, result: ReplayResult) -> None:
    from matplotlib.colors import ListedColormap

    poses = result.snapshot.top.poses()
    if not len(poses):
        return
    local_maps = [node.local_map for node in result.engine.nodes[: len(poses)]]
    grid = occupancy_grid(poses, local_maps)
    shade = np.where(grid.cells == UNKNOWN, 0, np.where(grid.cells == OCCUPIED, 2, 1))
    colours = ListedColormap(["0.85", "white", "black"])
    ax.imshow(
        shade,
        cmap=colours,
        vmin=0,
        vmax=2,
        origin="lower",
        extent=grid.extent,
        interpolation="nearest",
        zorder=0,
    )


def _draw_edges(ax: Axes, result: ReplayResult) -> None:
    from matplotlib.collections import LineCollection

    top = result.snapshot.top
    xy = top.poses()[:, :2]
    for kind, (colour, width, text) in EDGE_STYLES.items():
        segments = [(xy[e.i], xy[e.j]) for e in top.edges if e.kind == kind]
        z = 2 if kind == "temporal" else 3
        ax.add_collection(LineCollection(segments, colors=colour, linewidths=width, zorder=z))
        ax.plot([], [], color=colour, linewidth=width + 0.6, label=f"{text} ({len(segments)})")


def _draw_nodes(ax: Axes, result: ReplayResult, colours: dict[str, str]) -> None:
    top = result.snapshot.top
    xy = top.poses()[:, :2]
    labels = np.array([label or "" for label in top.most_likely_labels()], dtype=object)
    plain = labels == ""
    ax.scatter(
        xy[plain, 0],
        xy[plain, 1],
        s=6,
        color=UNLABELLED_COLOUR,
        zorder=4,
        label="node (no label)" if plain.any() else None,
    )
    for label in sorted(set(labels[~plain])):
        here = labels == label
        ax.scatter(
            xy[here, 0],
            xy[here, 1],
            s=46,
            color=colours.get(label, "k"),
            edgecolors="black",
            linewidths=0.5,
            zorder=5,
            label=label,
        )


def _draw_truth(ax: Axes, result: ReplayResult) -> None:
    path_xy = true_path_in_estimate(result)
    if len(path_xy):
        ax.plot(
            path_xy[:, 0],
            path_xy[:, 1],
            linestyle=(0, (4, 3)),
            linewidth=1.1,
            color=TRUE_PATH_COLOUR,
            zorder=3.5,
            label="ground truth (aligned)",
        )


def default_title(result: ReplayResult) -> str:
    """Tour, mode, node count, the top particle's weight and the headline metrics."""
    top = result.snapshot.top
    lines = [
        f"{result.tour}: {result.config.mode}, {len(top.nodes)} nodes, "
        f"top particle {top.index} (w = {top.weight:.2f})"
    ]
    metrics = result.metrics
    parts = []
    if "ate_rmse_m" in metrics:
        parts.append(f"ATE {metrics['ate_rmse_m']:.2f} m")
    if "topology_mass" in metrics:
        parts.append(f"topology mass {metrics['topology_mass']:.0%}")
    if "trans_mean_m" in metrics.get("relation_error", {}):
        parts.append(f"relation error {metrics['relation_error']['trans_mean_m']:.2f} m")
    if parts:
        lines.append(", ".join(parts))
    return "\n".join(lines)


def draw_map(
    ax: Axes, result: ReplayResult, title: str | None = None, colours: dict[str, str] | None = None
) -> None:
    """Draw the top particle's map into ``ax``: grid, topology, labelled nodes, truth."""
    colours = colours if colours is not None else label_colours(result.snapshot.vocabulary)
    _draw_grid(ax, result)
    _draw_edges(ax, result)
    _draw_truth(ax, result)
    _draw_nodes(ax, result, colours)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title if title is not None else default_title(result), fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=8, frameon=False)


def _new_figure(panels: int) -> Figure:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    # A bare Figure (no pyplot) so plotting never touches global GUI state.
    return Figure(figsize=(FIGURE_SIZE_IN * panels, FIGURE_SIZE_IN), dpi=DPI)


def _save(figure: Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))  # room for the legend below the axes
    figure.savefig(path, dpi=figure.dpi)
    return path


def plot_map(
    result: ReplayResult, path: Path, title: str | None = None, ax: Axes | None = None
) -> Path:
    """Figure 9 of the paper for one replay: write a PNG of the top particle to ``path``.

    With ``ax`` the map is drawn into that axes and its whole figure is saved.
    """
    figure = ax.figure if ax is not None else _new_figure(1)
    draw_map(ax if ax is not None else figure.add_subplot(), result, title)
    return _save(figure, path)


def plot_side_by_side(baseline: ReplayResult, semantic: ReplayResult, path: Path) -> Path:
    """Baseline (left) and semantic (right) maps of one tour, with shared label colours."""
    figure = _new_figure(2)
    colours = label_colours([*baseline.snapshot.vocabulary, *semantic.snapshot.vocabulary])
    axes = [figure.add_subplot(1, 2, k + 1) for k in range(2)]
    for ax, result in zip(axes, (baseline, semantic)):
        draw_map(ax, result, colours=colours)
    _share_limits(axes)
    return _save(figure, path)


def _share_limits(axes: list[Axes]) -> None:
    """One scale for every panel, so drift and map size compare at a glance."""
    x_limits = np.array([ax.get_xlim() for ax in axes])
    y_limits = np.array([ax.get_ylim() for ax in axes])
    for ax in axes:
        ax.set_xlim(x_limits[:, 0].min(), x_limits[:, 1].max())
        ax.set_ylim(y_limits[:, 0].min(), y_limits[:, 1].max())

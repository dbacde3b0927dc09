"""The reviewer's panel: particles by weight, topology groups, semantic/baseline switch,
which particle the map shows, the node inspector and routes to named regions.
"""

from __future__ import annotations

import html
from collections.abc import Callable

import numpy as np
import viser

from core.mapping.snapshot import ParticleSnapshot, Snapshot
from core.mapping.topology import NoRoute, Route
from frontend import colours as palette
from frontend.panels import PAD

RUNS = ("semantic", "baseline")  # offered before the session said which runs it has
TOP = "top"
NO_NODE = f"<div style='{PAD}'><i>no node selected</i></div>"
BAR_COLOUR, TOP_BAR_COLOUR = "#8fb4e3", "#1f77e6"


def particles_html(snapshot: Snapshot, shown: int) -> str:
    """One bar per particle, heaviest first, with its topology group and edge count."""
    group_of = {k: g for g, group in enumerate(snapshot.topology_groups) for k in group.particles}
    rows = []
    for particle in sorted(snapshot.particles, key=lambda p: (-p.weight, p.index)):
        colour = TOP_BAR_COLOUR if particle.index == snapshot.top_particle else BAR_COLOUR
        mark = " ◀" if particle.index == shown else ""
        group = group_of.get(particle.index, "?")
        rows.append(
            "<div style='display:flex;align-items:center;font-size:0.8em;margin:1px 0'>"
            f"<span style='width:2.6em'>#{particle.index}</span>"
            "<span style='flex:1;background:#eee;height:9px;margin-right:6px'>"
            f"<span style='display:block;height:9px;width:{100 * particle.weight:.1f}%;"
            f"background:{colour}'></span></span>"
            f"<span style='width:6.5em;white-space:nowrap'>{particle.weight:.3f} g{group}"
            f"{mark}</span></div>"
        )
    return f"<div style='{PAD}'>{''.join(rows)}</div>"


def groups_html(snapshot: Snapshot) -> str:
    """Topology groups (particles with identical edge sets) with their probability mass."""
    rows = [
        f"<tr><td>g{g}</td><td>{group.mass:.1%}</td><td>{group.edge_count}</td>"
        f"<td>{', '.join(str(k) for k in group.particles)}</td></tr>"
        for g, group in enumerate(snapshot.topology_groups)
    ]
    return (
        f"<table style='font-size:0.8em;width:100%;{PAD}'><tr><th align=left>group</th>"
        "<th align=left>mass</th><th align=left>edges</th><th align=left>particles</th>"
        f"</tr>{''.join(rows)}</table>"
    )


def node_html(particle: ParticleSnapshot, node_id: int) -> str:
    """Everything about one node of one particle: pose, 1-sigma, labels, edges."""
    if node_id >= len(particle.nodes):
        return f"<div style='{PAD}'><i>node {node_id} is not in this map</i></div>"
    node = particle.nodes[node_id]
    x, y, theta = node.pose
    sigma = np.sqrt(np.clip(np.diag(np.asarray(node.covariance, dtype=float)), 0, None))
    labels = sorted(node.labels.items(), key=lambda item: -item[1])[:6]
    label_rows = "".join(
        f"<tr><td>{html.escape(label)}</td><td>{p:.2f}</td>"
        f"<td>{node.label_counts.get(label, 0.0):+.1f}</td></tr>"
        for label, p in labels
    )
    edges = [
        (e.j if e.i == node_id else e.i, e.kind) for e in particle.edges if node_id in (e.i, e.j)
    ]
    edge_text = ", ".join(f"{other} ({kind})" for other, kind in sorted(edges)) or "none"
    return (
        f"<div style='font-size:0.85em;{PAD}'><b>node {node_id}</b> of particle "
        f"#{particle.index}, t = {node.t:.1f} s<br>"
        f"pose x {x:.2f} m, y {y:.2f} m, θ {np.degrees(theta):.1f}°<br>"
        f"1σ x {sigma[0]:.2f} m, y {sigma[1]:.2f} m, θ {np.degrees(sigma[2]):.1f}° "
        f"(node frame)<br>"
        + ("" if node.informative else "no language here yet: the prior<br>")
        + (
            f"<table style='width:100%'><tr><th align=left>label</th><th align=left>p</th>"
            f"<th align=left>Δα</th></tr>{label_rows}</table>"
            if labels
            else "no labels heard yet<br>"
        )
        + f"edges: {edge_text}</div>"
    )


class ReviewPanel:
    """Controls that change what the map shows, and what the reviewer reads about it."""

    def __init__(
        self,
        gui: viser.GuiApi,
        on_run: Callable[[str], None],
        on_particle: Callable[[int | None], None],
        on_route: Callable[[str], None],
        under_run: Callable[[], None] = lambda: None,
    ) -> None:
        """``under_run`` adds controls right under the run choice (the workbench)."""
        self.run = gui.add_dropdown("Run", RUNS, initial_value=RUNS[0])
        self.note = gui.add_html("")  # e.g. "this session has no baseline"
        under_run()
        self.particle = gui.add_dropdown("Particle", (TOP,), initial_value=TOP)
        self.route_text = gui.add_text("Route to", initial_value="", hint="a label, e.g. gym")
        self.route_button = gui.add_button("Show route")
        self.route_result = gui.add_html("")
        gui.add_markdown("**Node** (click one on the map)")
        self.inspector = gui.add_html(NO_NODE)
        gui.add_markdown("**Particles by weight**")
        self.particles = gui.add_html("")
        gui.add_markdown("**Topology groups**")
        self.groups = gui.add_html("")
        self.run.on_update(lambda event: event.client is not None and on_run(self.run.value))
        self.particle.on_update(
            lambda event: (
                event.client is not None
                and on_particle(None if self.particle.value == TOP else int(self.particle.value))
            )
        )
        self.route_button.on_click(lambda _event: on_route(self.route_text.value.strip()))

    def show(
        self,
        snapshot: Snapshot,
        shown: int,
        runs: tuple[str, ...] = RUNS,
        run: str = RUNS[0],
    ) -> None:
        """The runs the session has (``run`` shown), and the particle choices, weights and
        topology groups of ``snapshot``."""
        if tuple(self.run.options) != runs:
            self.run.options = runs
        if run in runs and self.run.value != run:
            self.run.value = run
        options = (TOP, *(str(k) for k in range(len(snapshot.particles))))
        if tuple(self.particle.options) != options:
            self.particle.options = options
        for handle, content in (
            (self.particles, particles_html(snapshot, shown)),
            (self.groups, groups_html(snapshot)),
        ):
            if handle.content != content:
                handle.content = content

    def show_note(self, text: str) -> None:
        """A warning under the run choice ("" clears it)."""
        content = f"<div style='font-size:0.85em;color:#d98200;{PAD}'>{html.escape(text)}</div>"
        content = content if text else ""
        if self.note.content != content:
            self.note.content = content

    def clear_inspector(self) -> None:
        """Nothing selected (another session's map is shown)."""
        self.inspector.content = NO_NODE

    def inspect(self, particle: ParticleSnapshot, node_id: int) -> None:
        """Describe node ``node_id`` of ``particle`` in the inspector."""
        self.inspector.content = node_html(particle, node_id)

    def show_route(self, label: str, route: Route | NoRoute | None) -> None:
        """The route found to ``label``, or why there is none (the API's words)."""
        if label and not self.route_text.value:
            self.route_text.value = label
        if not label:
            self.route_result.content = ""
        elif not isinstance(route, Route):
            reason = str(route) if route is not None else f"no route to “{label}”"
            self.route_result.content = (
                f"<div style='font-size:0.85em;color:#d62728;{PAD}'>{html.escape(reason)}</div>"
            )
        else:
            colour = palette.hex_colour(palette.ROUTE)
            self.route_result.content = (
                f"<div style='font-size:0.85em;{PAD}'><b style='color:{colour}'>"
                f"{route.length_m:.1f} m</b> to “{html.escape(label)}”: nodes "
                f"{route.nodes[0]} → {route.nodes[-1]} ({len(route.nodes)} nodes)</div>"
            )

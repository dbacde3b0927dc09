"""Warming the grounder's and proposals' kernels compiles what a tour then calls: nothing later.

Run in a fresh interpreter: in this one, other tests may have compiled the kernels already.
Every numba kernel of the modules is watched, the ones the entry points call included.
"""

from __future__ import annotations

import json
import subprocess
import sys

SCRIPT = """
import itertools, json, numba
from core.config import EngineConfig
from core.language import column_kernels, feature_kernels, graph_kernels, place_kernels
from core.mapping import proposals
from core.mapping.engine import Engine
from core.tours.io import TourReader
from core.tours.samples import resolve_tour
modules = (graph_kernels, feature_kernels, place_kernels, column_kernels, proposals)
kernels = {m.__name__ + "." + name: kernel for m in modules
           for name, kernel in vars(m).items()
           if isinstance(kernel, numba.core.registry.CPUDispatcher)}
signatures = lambda: {name: sorted(map(str, k.signatures)) for name, k in kernels.items()}
with TourReader(resolve_tour("offices")) as reader:
    engine = Engine(reader.header, EngineConfig(particles=3))  # it warms the grounder
    warmed = signatures()
    for count, message in enumerate(itertools.islice(reader, 9000)):
        engine.feed(message)
        if count >= 3000 and sum(len(p.groundings) for p in engine.particles) >= 3:
            break
print(json.dumps({"warmed": warmed, "after": signatures(), "nodes": len(engine.nodes),
                  "messages": count + 1,
                  "grounded": sum(len(p.groundings) for p in engine.particles),
                  "edges": max(len(p.edges) for p in engine.particles)}))
"""


def test_a_warmed_process_compiles_nothing_while_grounding_a_real_tour() -> None:
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True, timeout=900
    )
    run = json.loads(out.stdout.strip().splitlines()[-1])
    assert run["messages"] > 3000 and run["grounded"] >= 3  # the grounder's kernels ran
    assert run["edges"] > run["nodes"] - 1  # and loop closures were proposed and added
    public = ("dijkstra", "dijkstra_many", "any_within", "_csr", "pair_features", "_closeness")
    public += ("run_mask", "lane_mask")
    warmed = {name.rsplit(".", 1)[1]: sigs for name, sigs in run["warmed"].items()}
    assert all(warmed[name] for name in public)  # ready before the first message
    assert run["after"] == run["warmed"]

"""Building an engine warms every kernel a tour then calls: nothing compiles inside a node.

Run in a fresh interpreter: in this one, other tests may have compiled the kernels already.
Every numba kernel of every module under ``core`` is watched, not a list of modules: a list
written by hand missed the place kernels once, and they compiled inside a node (about 1 s
in a fresh install).
"""

from __future__ import annotations

import json
import subprocess
import sys

SCRIPT = """
import importlib, itertools, json, numba, pkgutil
import core
from core.config import EngineConfig
from core.mapping.engine import Engine
from core.tours.io import TourReader
from core.tours.samples import resolve_tour
modules = [importlib.import_module(m.name) for m in pkgutil.walk_packages(core.__path__, "core.")]
kernels = {m.__name__ + "." + name: kernel for m in modules
           for name, kernel in vars(m).items()
           if isinstance(kernel, numba.core.registry.CPUDispatcher)
           and kernel.py_func.__module__ == m.__name__}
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


def test_a_warmed_process_compiles_nothing_while_mapping_and_grounding_a_real_tour() -> None:
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True, timeout=900
    )
    run = json.loads(out.stdout.strip().splitlines()[-1])
    assert run["messages"] > 3000 and run["grounded"] >= 3  # the grounder's kernels ran
    assert run["edges"] > run["nodes"] - 1  # and loop closures were proposed and added
    warmed = run["warmed"]
    assert len(warmed) > 50  # the whole package's kernels, not a few modules
    public = (
        "core.language.graph_kernels.dijkstra",
        "core.language.graph_kernels.dijkstra_many",
        "core.language.graph_kernels.any_within",
        "core.language.graph_kernels._csr",
        "core.language.place_kernels.run_mask",
        "core.language.place_kernels.lane_mask",
        "core.language.feature_kernels.pair_features",
        "core.mapping.proposals._closeness",
        "core.mapping.match_kernels.bnb_search",
    )
    assert all(warmed[name] for name in public)  # ready before the first message
    assert run["after"] == run["warmed"]

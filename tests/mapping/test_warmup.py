"""Warming the matcher's kernels compiles exactly what a tour then calls: nothing later.

Run in a fresh interpreter: in this one, other tests may have compiled the kernels already.
"""

from __future__ import annotations

import json
import subprocess
import sys

SCRIPT = """
import itertools, json
from core.config import EngineConfig
from core.mapping import cell_kernels, field_kernels, match_kernels, refinement_kernels
from core.mapping import beam_kernels, moment_kernels, voxel_kernels
from core.mapping.engine import Engine
from core.tours.io import TourReader
from core.tours.samples import resolve_tour
kernels = (voxel_kernels.voxel_centroids, voxel_kernels.voxel_cells, voxel_kernels.cell_centroids,
           voxel_kernels.largest_squared_norm, voxel_kernels.voxel_count,
           beam_kernels.beam_points, field_kernels.stamp_points,
           cell_kernels.cells_of_points, match_kernels.bnb_search,
           moment_kernels.covariance_surface, moment_kernels.centred_weighted,
           refinement_kernels.gauss_newton)
signatures = lambda: [[str(s) for s in kernel.signatures] for kernel in kernels]
with TourReader(resolve_tour("stata_floor1")) as reader:
    engine = Engine(reader.header, EngineConfig(particles=3))  # its front end warms
    warmed = signatures()
    for message in itertools.islice(reader, 3000):
        engine.feed(message)
print(json.dumps({"warmed": warmed, "after": signatures(),
                  "matched": engine.front_end.matched, "verified": engine.verifier.matches_run}))
"""


def test_a_warmed_process_compiles_nothing_while_mapping_a_real_tour() -> None:
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True, timeout=600
    )
    run = json.loads(out.stdout.strip().splitlines()[-1])
    assert run["matched"] > 100 and run["verified"] > 0  # scans, edges and loops matched
    assert all(run["warmed"])  # every kernel ready before the first message
    assert run["after"] == run["warmed"]

"""The matcher's compiled kernels loaded before the first scan, not during a node.

numba compiles a kernel at its first call, or loads the machine code cached next to its
module: about 0.5 s for the first kernel of a process (numba's own start) and tens of ms
for each other one; in a fresh install the compilation takes seconds (about 6 s for the
voxel filter, field stamp and refinement kernels on this machine, loaded). ``warm`` runs
one small match and refinement of a synthetic room, so the kernels are ready before a tour's
first node; once per process and kernel setting, with the argument types (dtypes, layouts,
read-only flags) the matcher passes them, so no later call compiles again.
"""

from __future__ import annotations

import functools

import numpy as np

from core.config import MatcherSettings
from core.mapping.local_maps import (
    LocalMap,
    occupied_voxels,
    scan_points_base,
    voxel_downsample,
    voxel_keys,
    voxel_union,
)
from core.mapping.scan_matching import ScanMatcher

_WINDOW = (0.1, 0.1, 0.05)  # m, m, rad: a few cells and angle steps


def warm(config: MatcherSettings) -> None:
    """Compile or load the kernels ``config`` uses (nothing for the numpy kernels)."""
    if config.kernels == "compiled":
        _warm_once(config)


@functools.cache
def _warm_once(config: MatcherSettings) -> None:
    walls = _room_points()
    matcher = ScanMatcher(config, memo_size=2)
    reference = LocalMap(voxel_downsample(walls, config.resolution_m))
    occupied_voxels(walls, config.resolution_m)  # the adaptive filter of larger query maps
    voxel_union([(walls, voxel_keys(walls, config.resolution_m))])  # the front end's submap
    scan_points_base(np.hypot(walls[:, 0], walls[:, 1]), np.arange(len(walls)), np.zeros(3), 9.0)
    query = LocalMap(walls[::2] + [0.02, -0.01])
    result = matcher.match(reference, query, np.zeros(3), _WINDOW, _WINDOW[2])
    matcher.refine(reference, query, result)


def _room_points() -> np.ndarray:
    """The walls of a 3 m x 2 m room every 2 cm (n, 2), with a pillar to fix the heading."""
    x, y = np.arange(-1.5, 1.5, 0.02), np.arange(-1.0, 1.0, 0.02)
    walls = [
        np.column_stack([x, np.full_like(x, -1.0)]),
        np.column_stack([x, np.full_like(x, 1.0)]),
        np.column_stack([np.full_like(y, -1.5), y]),
        np.column_stack([np.full_like(y, 1.5), y]),
        np.array([[0.4, 0.3], [0.42, 0.3], [0.4, 0.32], [0.42, 0.32]]),
    ]
    return np.concatenate(walls)

"""Compiled places of the robot's path (numba, cached to disk): ``path_run`` and ``lane``.

``grounding_graph.path_run`` walks from a node along the path either way until a step turns
too far from the direction the robot came in or reaches a node too far away; ``lane`` adds
the nodes along the run's axis. The allocentric grounder asks for both on every retry of
every queued description, and in numpy each is a dozen array operations over the whole
path, however short the run. Here each is one loop that stops where the run ends.

The floats are numpy's, to the bit: the wrap is ``(x + π) % 2π − π`` (numba's ``%`` on
floats is CPython's, which numpy's ``remainder`` also follows), distances are the C
library's ``hypot`` (which ``numpy.hypot`` calls) and the rest are single ``+ − × ÷``
in numpy's order. The step headings stay numpy's ``arctan2`` (SIMD, not the C library's):
the caller passes them in (``grounding_graph.step_headings``). The graph tests check both
against their numpy and step-by-step references.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_TWO_PI = 2.0 * math.pi


@numba.njit(nogil=True, cache=True)
def run_mask(
    xy: np.ndarray, heading: np.ndarray, node: int, reach_m: float, turn_rad: float
) -> np.ndarray:
    """``path_run``'s place (n,) bool: node ``node`` (0 <= node < n) of the path ``xy (n,
    2)`` and the consecutive nodes either side of it, up to the first step whose heading
    (``heading (n - 1,)``: node k -> k + 1) turns more than ``turn_rad`` from the one into
    the node, or that reaches a node more than ``reach_m`` from it."""
    n = xy.shape[0]
    place = np.zeros(n, dtype=np.bool_)
    place[node] = True
    if n < 2:
        return place
    reference = heading[max(node - 1, 0)]
    x0, y0 = xy[node, 0], xy[node, 1]
    k = node
    while k < n - 1:  # step k reaches node k + 1
        turn = abs((heading[k] - reference + math.pi) % _TWO_PI - math.pi)
        if turn > turn_rad or math.hypot(xy[k + 1, 0] - x0, xy[k + 1, 1] - y0) > reach_m:
            break
        k += 1
        place[k] = True
    k = node - 1
    while k >= 0:  # step k (node k -> k + 1) reaches node k going back
        turn = abs((heading[k] - reference + math.pi) % _TWO_PI - math.pi)
        if turn > turn_rad or math.hypot(xy[k, 0] - x0, xy[k, 1] - y0) > reach_m:
            break
        place[k] = True
        k -= 1
    return place


@numba.njit(nogil=True, cache=True)
def lane_mask(
    xy: np.ndarray, node: int, run: np.ndarray, reach_m: float, half_width_m: float
) -> np.ndarray:
    """``lane``'s hallway (n,) bool: the ``run (n,)`` through ``node`` and every node within
    ``half_width_m`` of the axis from the run's first node to its last and within
    ``reach_m`` of ``node`` (the run alone when its ends coincide)."""
    n = xy.shape[0]
    first, last = -1, -1
    for k in range(n):
        if run[k]:
            if first < 0:
                first = k
            last = k
    ax, ay = xy[last, 0] - xy[first, 0], xy[last, 1] - xy[first, 1]
    length = math.hypot(ax, ay)
    hallway = run.copy()
    if length == 0.0:
        return hallway
    ux, uy = ax / length, ay / length
    x0, y0 = xy[node, 0], xy[node, 1]
    for k in range(n):
        ox, oy = xy[k, 0] - x0, xy[k, 1] - y0
        if abs(ox * uy - oy * ux) <= half_width_m and math.hypot(ox, oy) <= reach_m:
            hallway[k] = True
    return hallway

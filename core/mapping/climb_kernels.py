"""The local fit's climb compiled (numba, cached to disk, GIL released): ``local_fit``.

One call climbs the correlative search's objective on its grid from a start cell until no
neighbour is better, with the kernels the numpy-level loop called per move
(``cell_kernels.cells_of_points`` and ``window_sums``), so the cells, sums and moves are
the same: only the Python between the moves is gone (a few small numpy calls a move, about
half the climb's time on stata_floor8).
"""

from __future__ import annotations

import numba
import numpy as np

from core.mapping.cell_kernels import cells_of_points, window_sums

LEFT = -1  # the climb reached the window's outermost cells
UNSETTLED = -2  # it moved its most moves and still rose
TIED = -3  # it stopped on a plateau: a neighbour scores as much (the search's tie rule decides)
BEATEN = -4  # a heading of the window a neighbourhood away scores more


@numba.njit(nogil=True, cache=True)
def _beaten(
    values: np.ndarray,
    points: np.ndarray,
    grid: tuple[float, float, float, float, float],
    tables: tuple[np.ndarray, np.ndarray, np.ndarray],
    at: np.ndarray,
    half_angles: int,
    neighbours_rc: np.ndarray,
    spread: int,
    here: int,
) -> bool:
    """Whether some heading of the window, every ``spread`` steps from the optimum's across
    it, scores more than ``here`` at the optimum's translation or a neighbour's: a heading
    slip past the climb's basin (real logs' odometry loses several degrees in a turn)."""
    start_x, start_y, origin_x, origin_y, res = grid
    cos_k, sin_k, penalty_k = tables
    middle = (cos_k.shape[0] - 1) // 2
    first = at[2] - ((at[2] + half_angles) // spread) * spread
    count = (half_angles - first) // spread + 1
    index = np.empty(count, dtype=np.int64)
    for m in range(count):
        index[m] = middle + first + m * spread
    shift_x = (start_x + at[1] * res) - origin_x
    shift_y = (start_y + at[0] * res) - origin_y
    rows, cols = cells_of_points(cos_k[index], sin_k[index], points, shift_x, shift_y, res)
    sums = window_sums(values, rows, cols, neighbours_rc)
    for m in range(count):
        for k in range(neighbours_rc.shape[0]):
            if sums[m, k] - penalty_k[index[m]] > here:
                return True
    return False


@numba.njit(nogil=True, cache=True)
def climb_grid(
    values: np.ndarray,
    points: np.ndarray,
    grid: tuple[float, float, float, float, float],
    tables: tuple[np.ndarray, np.ndarray, np.ndarray],
    at: np.ndarray,
    limits: np.ndarray,
    neighbours_rc: np.ndarray,
    spread: int,
    moves: int,
) -> tuple[int, int]:
    """Climb from cell ``at`` (row, col, angle offsets from the start, written in place);
    grid = (start x, start y, field origin x, origin y, resolution); tables = cos, sin and
    heading penalty of every angle offset k, at index k + offset (the tables' middle).
    Returns (moves made, the optimum's field sum) or (``LEFT``, ``UNSETTLED``, ``TIED`` or
    ``BEATEN``, 0): a strict local optimum only, as a plateau's pose is the window's tie
    rule's, and one no heading of the window across it beats (``_beaten``)."""
    start_x, start_y, origin_x, origin_y, res = grid
    cos_k, sin_k, penalty_k = tables
    middle = (cos_k.shape[0] - 1) // 2
    centre = (neighbours_rc.shape[0] - 1) // 2
    n_angles = 2 * spread + 1
    for move in range(moves):
        for axis in range(3):
            if abs(at[axis]) >= limits[axis]:
                return LEFT, 0
        low = middle + at[2] - spread
        shift_x = (start_x + at[1] * res) - origin_x
        shift_y = (start_y + at[0] * res) - origin_y
        rows, cols = cells_of_points(
            cos_k[low : low + n_angles], sin_k[low : low + n_angles], points, shift_x, shift_y, res
        )
        sums = window_sums(values, rows, cols, neighbours_rc)
        best_a, best_k, ties = 0, 0, 0
        best = sums[0, 0] - penalty_k[low]
        here = sums[spread, centre] - penalty_k[low + spread]
        for a in range(n_angles):
            for k in range(neighbours_rc.shape[0]):
                value = sums[a, k] - penalty_k[low + a]
                ties += value == here
                if value > best:
                    best, best_a, best_k = value, a, k
        if best <= here:
            if ties > 1:
                return TIED, 0
            if _beaten(values, points, grid, tables, at, limits[2], neighbours_rc, spread, here):
                return BEATEN, 0
            return move, sums[spread, centre]
        at[0] += neighbours_rc[best_k, 0]
        at[1] += neighbours_rc[best_k, 1]
        at[2] += best_a - spread
    return UNSETTLED, 0

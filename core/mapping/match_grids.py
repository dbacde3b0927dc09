"""The grids a correlative scan matcher scores against (Olson 2009; Hess et al. 2016).

* ``LikelihoodField``: per cell of the reference, exp(-d^2 / 2 sigma^2) for the distance d
  to the nearest reference point, quantized to uint8 so that sums of many cells are exact
  integers (branch and bound and exhaustive search then agree bit for bit).
* ``PooledPyramid``: level h holds, per cell, the max of the field over the 2^h x 2^h
  window anchored at that cell (Hess et al. 2016, section V.C), so a coarse search node's
  score bounds the scores of every translation it covers. The levels are padded and
  flattened so a candidate is scored with one integer add per point (see ``flat_bases``).

Cells are indexed [row, col] = [y, x]; ``origin_xy`` is the corner of cell [0, 0].
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from core.mapping.cell_kernels import cells_of_points, window_sums
from core.mapping.field_kernels import stamp_points
from core.mapping.local_maps import rasterize_points
from core.mapping.match_kernels import frozen_view

FIELD_SCALE = 255  # a query point exactly on a reference point scores this much
_MARGIN_SIGMAS = 4.0  # the field is cut to 0 beyond this many sigmas (exp(-8) ~ 3e-4)
_CHUNK_ELEMENTS = 1 << 20  # bound on (candidates x points) gathered at once


@dataclass(frozen=True)
class LikelihoodField:
    """uint8 values (rows, cols); origin_xy (2,) metres in the reference frame."""

    values: np.ndarray
    origin_xy: np.ndarray
    resolution_m: float


def likelihood_field(
    points_ref: np.ndarray, resolution_m: float, sigma_m: float, compiled: bool = True
) -> LikelihoodField:
    """The quantized likelihood field of reference points (n, 2), reference frame.

    ``compiled``: stamped around each point's cell from a table by squared cell distance
    (``field_kernels.stamp_points``); else from OpenCV's exact distance transform. The same
    values: the nearest occupied cell decides both.
    """
    if compiled:
        points = np.ascontiguousarray(points_ref, dtype=np.float64).reshape(-1, 2)
        if len(points) == 0:
            return likelihood_field(points, resolution_m, sigma_m, compiled=False)
        stencil = _field_stencil(resolution_m, sigma_m)
        values, origin_xy = stamp_points(
            frozen_view(points), resolution_m, _MARGIN_SIGMAS * sigma_m, stencil
        )
        values.flags.writeable = False
        return LikelihoodField(values, origin_xy, resolution_m)
    occupied, origin_xy = rasterize_points(
        points_ref, resolution_m, margin_m=_MARGIN_SIGMAS * sigma_m
    )
    free = np.where(occupied > 0, 0, 255).astype(np.uint8)
    distance = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    values = _quantized(np.asarray(distance, dtype=np.float32), resolution_m, sigma_m)
    values.flags.writeable = False
    return LikelihoodField(values, origin_xy, resolution_m)


def _quantized(distance_cells: np.ndarray, resolution_m: float, sigma_m: float) -> np.ndarray:
    """uint8 field values of float32 distances in cells (float32 keeps exp() cheap)."""
    distance_m = distance_cells * np.float32(resolution_m)
    likelihood = np.exp(np.float32(-0.5 / sigma_m**2) * distance_m**2)
    likelihood[distance_m > _MARGIN_SIGMAS * sigma_m] = 0.0
    return np.rint(likelihood * FIELD_SCALE).astype(np.uint8)


@functools.lru_cache(maxsize=32)
def _field_table(resolution_m: float, sigma_m: float) -> np.ndarray:
    """Field value by squared cell distance d2 = dr^2 + dc^2, up to the last non-zero."""
    reach = math.ceil(_MARGIN_SIGMAS * sigma_m / resolution_m) + 1
    d2 = np.arange(reach * reach + 1)
    table = _quantized(np.sqrt(d2.astype(np.float32)), resolution_m, sigma_m)
    table = table[: int(np.flatnonzero(table)[-1]) + 1] if table.any() else table[:1]
    table.flags.writeable = False
    return table


@functools.lru_cache(maxsize=32)
def _field_stencil(resolution_m: float, sigma_m: float) -> np.ndarray:
    """(k, 3) int64 (d_row, d_col, value): every cell offset whose field value
    (``_field_table`` by squared distance) is not zero; shared, never written."""
    table = _field_table(resolution_m, sigma_m)
    reach = math.isqrt(len(table) - 1)
    grid = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    d_row, d_col = grid[0].ravel(), grid[1].ravel()
    d2 = d_row**2 + d_col**2
    keep = d2 < len(table)
    keep[keep] = table[d2[keep]] > 0
    stencil = np.stack([d_row[keep], d_col[keep], table[d2[keep]].astype(np.int64)], axis=1)
    stencil.flags.writeable = False
    return stencil


def point_cells(
    field: LikelihoodField,
    points_query: np.ndarray,
    thetas_rad: np.ndarray,
    t_ref_query_xy: np.ndarray,
    compiled: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Field cells (rows, cols), each (angles, n) int64, of query points (n, 2) placed
    with rotation thetas_rad (angles,) and translation t_ref_query_xy (2,).
    ``compiled``: the same cells from ``cell_kernels.cells_of_points``."""
    if compiled:
        return cells_of_points(
            np.cos(thetas_rad),
            np.sin(thetas_rad),
            frozen_view(np.ascontiguousarray(points_query, dtype=np.float64)),
            float(t_ref_query_xy[0] - field.origin_xy[0]),
            float(t_ref_query_xy[1] - field.origin_xy[1]),
            float(field.resolution_m),
        )
    c, s = np.cos(thetas_rad)[:, None], np.sin(thetas_rad)[:, None]
    qx, qy = points_query[:, 0][None, :], points_query[:, 1][None, :]
    x = c * qx - s * qy + (t_ref_query_xy[0] - field.origin_xy[0])
    y = s * qx + c * qy + (t_ref_query_xy[1] - field.origin_xy[1])
    rows = np.floor(y / field.resolution_m).astype(np.int64)
    cols = np.floor(x / field.resolution_m).astype(np.int64)
    return rows, cols


def field_sums(
    field: LikelihoodField, rows: np.ndarray, cols: np.ndarray, offsets_rc: np.ndarray
) -> np.ndarray:
    """Plain, bounds-checked scores: for each integer offset (k, 2) [drow, dcol], the sum
    of field values at cells (rows + drow, cols + dcol) of points (n,); 0 off the grid."""
    n_rows, n_cols = field.values.shape
    flat = field.values.ravel()
    per_chunk = max(1, _CHUNK_ELEMENTS // max(1, rows.size))
    sums = np.zeros(len(offsets_rc), dtype=np.int64)
    for start in range(0, len(offsets_rc), per_chunk):
        block = offsets_rc[start : start + per_chunk]
        r = rows[None, :] + block[:, :1]
        c = cols[None, :] + block[:, 1:]
        inside = (r >= 0) & (r < n_rows) & (c >= 0) & (c < n_cols)
        values = np.where(inside, flat[np.where(inside, r * n_cols + c, 0)], 0)
        sums[start : start + per_chunk] = values.sum(axis=1, dtype=np.int64)
    return sums


def all_field_sums(
    field: LikelihoodField,
    rows: np.ndarray,
    cols: np.ndarray,
    offsets_rc: np.ndarray,
    compiled: bool = True,
) -> np.ndarray:
    """``field_sums`` for every angle: rows, cols (angles, n) -> sums (angles, k) int64."""
    if compiled:
        values = np.ascontiguousarray(field.values)  # the kernel reads it flat
        return window_sums(values, rows, cols, np.ascontiguousarray(offsets_rc))
    return np.stack([field_sums(field, rows[a], cols[a], offsets_rc) for a in range(len(rows))])


@dataclass(frozen=True)
class PooledPyramid:
    """Max-pooled copies of a field for a search of +-half_rc cells, flattened.

    ``levels[h]`` is the padded grid (pad_rc[0] rows and pad_rc[1] cols before the field,
    bottom/right pads after it) raveled with row length ``stride``. A point at field cell
    (r, c) and search offset (dr, dc) reads index flat_base + (dr + half_r) * stride
    + (dc + half_c), always in bounds.
    """

    levels: tuple[np.ndarray, ...]
    field_shape: tuple[int, int]
    half_rc: tuple[int, int]
    pad_rc: tuple[int, int]
    stride: int

    @property
    def top(self) -> int:
        return len(self.levels) - 1


def pooled_pyramid(field: LikelihoodField, half_rc: tuple[int, int], top: int) -> PooledPyramid:
    """Levels 0..top of the field, padded for offsets within +-half_rc cells.

    A point whose reads could touch the field has row in [-(half + 2^top - 1),
    rows + half); its reads then span [row - half, row + half]: padding 2 half + 2^top
    before and 2 half + 1 after keeps them, and a far-away sentinel, inside the grid.
    """
    (half_r, half_c), size = half_rc, 1 << top
    pad_r, pad_c = 2 * half_r + size, 2 * half_c + size
    grid = np.pad(
        np.asarray(field.values, dtype=np.uint8), ((pad_r, 2 * half_r + 1), (pad_c, 2 * half_c + 1))
    )
    levels = [grid]
    for h in range(1, top + 1):
        step, pooled = 1 << (h - 1), levels[-1].copy()
        np.maximum(pooled[:, :-step], pooled[:, step:], out=pooled[:, :-step])
        np.maximum(pooled[:-step, :], pooled[step:, :], out=pooled[:-step, :])
        levels.append(pooled)
    return PooledPyramid(
        tuple(level.ravel() for level in levels),
        field.values.shape,
        (half_r, half_c),
        (pad_r, pad_c),
        grid.shape[1],
    )


def pooled_levels(field: LikelihoodField, top: int) -> np.ndarray:
    """The compiled search's pyramid (``match_kernels.bnb_search``): levels 0..top, each
    (rows + 2^top, cols + 2^top) with the field 2^top cells in (zeros before it), level h
    the max over the 2^h x 2^h window anchored at each cell (zeros past the far edges). It
    depends on the field and ``top`` only, not on the window, so one serves every search
    of that reference. Level h is the max of level h - 1 at the four corners 2^(h-1)
    apart, whose windows tile the 2^h one: rows s apart, then columns s apart, each one
    maximum over the raveled grid (contiguous, so vectorized; 2.5 times faster than
    OpenCV's dilation), the last s columns of each row then set apart (no partner)."""
    size = 1 << top
    n_rows, n_cols = field.values.shape
    levels = np.empty((top + 1, n_rows + size, n_cols + size), dtype=np.uint8)
    levels[0, :size], levels[0, size:, :size], levels[0, size:, size:] = 0, 0, field.values
    rows_max = np.empty(levels.shape[1:], dtype=np.uint8)
    spare, width = rows_max.reshape(-1), levels.shape[2]
    for h in range(1, top + 1):
        step, below = 1 << (h - 1), levels[h - 1].reshape(-1)
        np.maximum(below[: -step * width], below[step * width :], out=spare[: -step * width])
        spare[-step * width :] = below[-step * width :]
        np.maximum(spare[:-step], spare[step:], out=levels[h].reshape(-1)[:-step])
        levels[h, :, -step:] = rows_max[:, -step:]
    levels.flags.writeable = False
    return levels


def flat_bases(pyramid: PooledPyramid, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Flat index (same shape as rows/cols) of each point at search offset (-half, -half).

    Points that can never read a field cell at any offset and level are moved to a
    sentinel cell whose every read is a padding zero, so arrays stay rectangular.
    """
    (n_rows, n_cols), (half_r, half_c) = pyramid.field_shape, pyramid.half_rc
    reach = (1 << pyramid.top) - 1
    touches = (
        (rows >= -(half_r + reach))
        & (rows < n_rows + half_r)
        & (cols >= -(half_c + reach))
        & (cols < n_cols + half_c)
    )
    rows = np.where(touches, rows, n_rows + half_r)
    cols = np.where(touches, cols, n_cols + half_c)
    base_r = rows + pyramid.pad_rc[0] - half_r
    base_c = cols + pyramid.pad_rc[1] - half_c
    return (base_r * pyramid.stride + base_c).astype(np.intp)


def pooled_sums(
    pyramid: PooledPyramid,
    level: int,
    bases: np.ndarray,
    angle_index: np.ndarray,
    offsets_flat: np.ndarray,
) -> np.ndarray:
    """Per candidate k, the sum over points of level values: bases (angles, n) from
    ``flat_bases``, angle_index (k,) and offsets_flat (k,) = dr' * stride + dc' with
    dr' = dr + half_r >= 0; returns (k,) int64."""
    grid = pyramid.levels[level]
    per_chunk = max(1, _CHUNK_ELEMENTS // max(1, bases.shape[1]))
    sums = np.empty(len(offsets_flat), dtype=np.int64)
    for start in range(0, len(offsets_flat), per_chunk):
        stop = start + per_chunk
        index = np.take(bases, angle_index[start:stop], axis=0)
        index += offsets_flat[start:stop, None]
        sums[start:stop] = np.take(grid, index).sum(axis=1, dtype=np.int64)
    return sums

"""A simulated 2D LIDAR: exact grid ray casting, vectorized over every beam of many scans.

Each ray walks the grid cell by cell (Amanatides & Woo's DDA); all rays of a batch step in
lockstep as numpy arrays, and rays that hit a wall, leave the grid or pass ``range_max``
drop out, so the work follows the number of cells actually crossed. The range is the
distance from the laser to where the ray enters the first wall cell, so it is exact to
within one cell of the rasterized wall. Misses are NaN (written ``null`` in a tour).
"""

from __future__ import annotations

import numpy as np

from core.tours.format import LaserGeometry
from core.tours.simulation.world import World

_FREE, _WALL, _OUTSIDE = 0, 1, 2
_SCANS_PER_BATCH = 256


def _coded_grid(world: World) -> np.ndarray:
    """The wall grid with a one-cell border coded OUTSIDE, flattened (x-major)."""
    codes = np.pad(world.occupied.astype(np.uint8), 1, constant_values=_OUTSIDE)
    return codes.ravel()


def _dda_setup(origin: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per-axis DDA state: first cell, step (+-1), distance to first boundary, per cell."""
    cell = np.floor(origin).astype(np.int64)
    step = np.where(direction > 0.0, 1, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_delta = np.where(direction != 0.0, 1.0 / np.abs(direction), np.inf)
        boundary = cell + (direction > 0.0)
        t_max = np.where(direction != 0.0, (boundary - origin) / direction, np.inf)
    return cell, step, t_max, t_delta


def _march(
    codes: np.ndarray, live: np.ndarray, rays: dict[str, np.ndarray], limit_cells: float
) -> tuple[np.ndarray, np.ndarray]:
    """Step the live rays cell by cell; returns (ray index, distance in cells) of hits.

    ``rays`` holds per-ray arrays: ``flat`` cell index, ``tx``/``ty`` distance to the next
    x/y boundary, ``dx``/``dy`` distance per cell, ``sx``/``sy`` flat index step.
    """
    hit_rays, hit_cells = [], []
    while live.size:
        along_x = rays["tx"] < rays["ty"]
        t = np.where(along_x, rays["tx"], rays["ty"])
        rays["flat"] = rays["flat"] + np.where(along_x, rays["sx"], rays["sy"])
        rays["tx"] = np.where(along_x, rays["tx"] + rays["dx"], rays["tx"])
        rays["ty"] = np.where(along_x, rays["ty"], rays["ty"] + rays["dy"])
        code = codes[rays["flat"]]
        hit = (code == _WALL) & (t <= limit_cells)
        hit_rays.append(live[hit])
        hit_cells.append(t[hit])
        keep = (code == _FREE) & (t <= limit_cells)
        live = live[keep]
        rays = {name: values[keep] for name, values in rays.items()}
    return np.concatenate(hit_rays or [[]]).astype(int), np.concatenate(hit_cells or [[]])


def cast_rays(
    world: World, origins_m: np.ndarray, angles_rad: np.ndarray, range_max_m: float
) -> np.ndarray:
    """Range (m) from each origin (N, 2, world frame) along each world angle (N,).

    NaN where nothing is hit within ``range_max_m`` or the ray leaves the grid; 0 for a
    ray that starts inside a wall.
    """
    res = world.resolution_m
    size_x, size_y = world.occupied.shape
    codes = _coded_grid(world)
    start = (origins_m - np.asarray(world.origin_m)) / res + 1.0  # +1: the border cell
    direction = np.stack([np.cos(angles_rad), np.sin(angles_rad)], axis=1)
    (cx, sx, tx, dx), (cy, sy, ty, dy) = (_dda_setup(start[:, k], direction[:, k]) for k in (0, 1))
    inside = (cx >= 1) & (cy >= 1) & (cx <= size_x) & (cy <= size_y)
    flat = np.where(inside, cx * (size_y + 2) + cy, 0)
    ranges = np.full(len(angles_rad), np.nan)
    ranges[inside & (codes[flat] == _WALL)] = 0.0
    live = np.flatnonzero(inside & (codes[flat] == _FREE))
    rays = {"flat": flat, "tx": tx, "ty": ty, "dx": dx, "dy": dy, "sx": sx * (size_y + 2), "sy": sy}
    hit_rays, hit_cells = _march(
        codes, live, {k: v[live] for k, v in rays.items()}, range_max_m / res
    )
    ranges[hit_rays] = hit_cells * res
    return ranges


def laser_poses(T_world_base: np.ndarray, laser: LaserGeometry) -> np.ndarray:
    """T_world_laser (N, 3: x, y, theta) from base poses (N, 3) and the laser mount."""
    x, y, theta = T_world_base[:, 0], T_world_base[:, 1], T_world_base[:, 2]
    m = laser.mount
    return np.stack(
        [
            x + np.cos(theta) * m.x - np.sin(theta) * m.y,
            y + np.sin(theta) * m.x + np.cos(theta) * m.y,
            theta + m.theta,
        ],
        axis=1,
    )


def simulate_scans(
    world: World,
    T_world_base: np.ndarray,
    laser: LaserGeometry,
    range_noise_std_m: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Noisy ranges (N scans, beam_count) in metres, rounded to mm; NaN = no return.

    Noise is gaussian with ``range_noise_std_m``; a noisy range is clipped at 0, and
    ranges below ``range_min`` or at/above ``range_max`` become NaN.
    """
    beams = laser.beam_angles_rad()
    out = np.empty((len(T_world_base), laser.beam_count))
    for first in range(0, len(T_world_base), _SCANS_PER_BATCH):
        poses = laser_poses(T_world_base[first : first + _SCANS_PER_BATCH], laser)
        origins = np.repeat(poses[:, :2], len(beams), axis=0)
        angles = (poses[:, 2:3] + beams[None, :]).ravel()
        ranges = cast_rays(world, origins, angles, laser.range_max).reshape(len(poses), -1)
        out[first : first + len(poses)] = ranges
    noisy = np.maximum(out + rng.normal(0.0, range_noise_std_m, out.shape), 0.0)
    noisy = np.round(noisy, 3)
    noisy[(noisy < laser.range_min) | (noisy >= laser.range_max)] = np.nan
    return noisy

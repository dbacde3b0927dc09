"""A scan's returns as points in the laser frame, compiled (numba, cached to disk).

``local_maps.scan_points_base`` keeps the beams with a return (finite, positive, nearer
than the range limit) and places each at range times its direction. The directions (the
cosines and sines of the beam angles) are a laser's, the same for all its scans, so the
node builder computes them once per geometry; numpy's cosine of one angle does not depend
on the other angles of the array (checked on 4,800 random arrays and masks), so the
products are the floats of the per-scan numpy code.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(nogil=True, cache=True)
def beam_points(
    ranges_m: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray, max_range_m: float
) -> np.ndarray:
    """Points (k, 2) r * (cos, sin) of the beams with 0 < r < max_range_m (NaN: none), in
    beam order; ranges and directions (beams,)."""
    points = np.empty((ranges_m.shape[0], 2))
    k = 0
    for i in range(ranges_m.shape[0]):
        r = ranges_m[i]
        if np.isfinite(r) and r > 0.0 and r < max_range_m:
            points[k, 0] = r * cos_a[i]
            points[k, 1] = r * sin_a[i]
            k += 1
    return points[:k].copy()

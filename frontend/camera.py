"""Where a browser's camera looks: straight down at an extent of the map, in the part of the
canvas the GUI panel leaves free.

Pure numpy over a browser's reported canvas (aspect, width, field of view); the scene
(``frontend.scene``) decides what to frame: the whole map, both panes side by side, the
robot (follow), or one place.
"""

from __future__ import annotations

import numpy as np
import viser

CANVAS_ASPECT = 1.55  # width / height of a typical browser canvas
MAP_SHARE = 0.7  # the GUI panel floats over the right of the canvas; the map keeps left of it
PANEL_PX = 400  # the panel's width at control_width="large"
FIELD_OF_VIEW_RAD = 75.0 * np.pi / 180.0
MARGIN_M = 5.0  # around the nodes when framing a map
FOCUS_HALF_M = 15.0  # half the side of the square a place or the robot is shown in


def view_of(camera: viser.CameraHandle | None) -> tuple[float, float, float]:
    """(aspect, map share, vertical fov rad) of a browser's canvas: measured once the browser
    reported its camera, else typical values. The panel is ``PANEL_PX`` wide at any size."""
    try:
        if camera is None or camera.update_timestamp == 0.0:
            return CANVAS_ASPECT, MAP_SHARE, FIELD_OF_VIEW_RAD
        share = float(np.clip(1.0 - PANEL_PX / camera.image_width, 0.35, 1.0))
        return camera.aspect, share, camera.fov
    except (AssertionError, ZeroDivisionError):
        return CANVAS_ASPECT, MAP_SHARE, FIELD_OF_VIEW_RAD


def top_down_camera(
    extent: np.ndarray,
    aspect: float = CANVAS_ASPECT,
    map_share: float = MAP_SHARE,
    fov_rad: float = FIELD_OF_VIEW_RAD,
) -> tuple[np.ndarray, np.ndarray]:
    """Camera position and target that show (x_min, y_min, x_max, y_max) from above, in
    the left ``map_share`` of a canvas of ``aspect`` (width / height)."""
    centre = (extent[:2] + extent[2:]) / 2
    width, height = extent[2:] - extent[:2]
    seen_height = max(height, width / (aspect * map_share))
    altitude = 1.02 * seen_height / (2 * np.tan(fov_rad / 2))
    target = np.array([centre[0] + (0.5 - map_share / 2) * aspect * seen_height, centre[1], 0.0])
    # A hair south of vertical keeps +y up on screen with the scene's +z up direction.
    return target + (0.0, -0.01 * altitude, altitude), target


def around(xy: tuple[float, float], half_m: float = FOCUS_HALF_M) -> np.ndarray:
    """The square extent (x_min, y_min, x_max, y_max) of side ``2 half_m`` centred on ``xy``."""
    return np.array([xy[0] - half_m, xy[1] - half_m, xy[0] + half_m, xy[1] + half_m])


def union(a: np.ndarray | None, b: np.ndarray | None) -> np.ndarray | None:
    """The extent covering both (either may be None)."""
    if a is None or b is None:
        return a if b is None else b
    return np.concatenate([np.minimum(a[:2], b[:2]), np.maximum(a[2:], b[2:])])


def look(camera: viser.CameraHandle | None, extent: np.ndarray) -> None:
    """Point ``camera`` (if any) down at ``extent`` on its own canvas."""
    if camera is not None:
        camera.position, camera.look_at = top_down_camera(extent, *view_of(camera))

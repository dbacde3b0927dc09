"""Features of a grounding path for the G³ model (paper 4.3.1, eqs. 17-18).

A relation such as "the gym is down the hall" is grounded on the path that starts at the
robot's node (when the words were said), passes through a landmark node and ends at a figure
node, each leg a shortest path through the particle's topology
(``core.language.grounding_graph``). ``path_features`` turns explicit legs (say from
``astar_path``) into the feature vector: it is the reference implementation.

``batch_features`` gives the same numbers for every figure at once: one Dijkstra tree from
the landmark yields every landmark→figure leg and (the graph being undirected) the
robot→landmark leg, one tree from the robot gives robot→figure distances. On graphs whose
shortest paths are unique, both agree (a test checks it); with ties either shortest path
may be picked.

All positions are world metres, headings radians (REP-103). Features are scaled to order 1
(lengths in units of 10 m, turns in units of π) and clipped so far-away nodes cannot
dominate a logistic model.
"""

from __future__ import annotations

import math

import numpy as np

from core.language.feature_kernels import pair_features
from core.language.grounding_graph import (
    WAY_HALF_WIDTH_M,
    WAY_SPREAD,
    GroundingGraph,
    ShortestPathForest,
    ShortestPathTree,
    way_band,
)
from core.se2 import wrap_angle

FEATURE_NAMES: tuple[str, ...] = (
    "bias",
    "path_before_landmark_10m",  # robot → landmark path length
    "path_after_landmark_10m",  # landmark → figure path length
    "path_after_landmark_log",  # log(1 + length / 2 m): lets a model peak at a distance
    "figure_landmark_dist_10m",  # straight line
    "figure_landmark_near",  # exp(-(d / 4 m)^2)
    "robot_landmark_dist_10m",  # straight line
    "turn_before_landmark_pi",  # Σ|turn| from the robot's heading up to the landmark
    "turn_after_landmark_pi",  # Σ|turn| at and after the landmark, up to the figure
    "continue_cos",  # cos(direction into landmark, direction landmark → figure)
    "straightness_after",  # straight line / path length, landmark → figure
    "heading_to_figure_cos",  # cos(robot heading, direction robot → figure)
    "heading_to_landmark_cos",  # cos(robot heading, direction robot → landmark)
    "beyond_landmark_10m",  # projection of landmark → figure on robot → landmark
    "lateral_offset_10m",  # |perpendicular| part of that
    "detour_10m",  # d(r,l) + d(l,f) - d(r,f): 0 when the landmark is on the way
    "away_gain_10m",  # d(l,f) - d(l,r): figure farther from the landmark than robot
    "figure_is_landmark",
    "figure_is_robot",
    "way_past_figure_10m",  # how far the figure is from the far end of the way ahead
)
N_FEATURES = len(FEATURE_NAMES)
_LENGTH_M = 10.0
_MAX_SCALED = 6.0


def way_past_figure(xy_m: np.ndarray, robot_node: int, heading_rad: float) -> np.ndarray:
    """Per node (n,): how far (m) the node is from the far end of the way the robot faces
    (``way_ahead``): how far the way goes on past it along the heading (about 0 at the far
    end of the hallway ahead, negative past its end), plus how far it lies off to the side
    of the way's band (a room around a corner, well away from the end, is not at it)."""
    along, lateral, way = way_band(xy_m, robot_node, heading_rad)
    aside = np.maximum(lateral - (WAY_HALF_WIDTH_M + WAY_SPREAD * np.maximum(along, 0.0)), 0.0)
    return (float(along[way].max()) if way.any() else 0.0) - along + aside


def _leg(xy: np.ndarray, path: list[int]) -> tuple[float, float, float | None, float | None]:
    """Length, Σ|turn| at interior nodes, first and last edge directions of a node path."""
    steps = np.diff(xy[path], axis=0)
    if len(steps) == 0:
        return 0.0, 0.0, None, None
    angles = np.arctan2(steps[:, 1], steps[:, 0])
    turns = np.abs(wrap_angle(np.diff(angles)))
    return (
        float(np.hypot(steps[:, 0], steps[:, 1]).sum()),
        float(turns.sum()),
        float(angles[0]),
        float(angles[-1]),
    )


def path_features(
    graph: GroundingGraph,
    robot_heading_rad: float,
    path_rl: list[int],
    path_lf: list[int],
    dist_rf_m: float,
) -> np.ndarray:
    """Features (N_FEATURES,) of explicit legs robot→landmark and landmark→figure (reference)."""
    xy = graph.xy_m
    r, lm, f = path_rl[0], path_rl[-1], path_lf[-1]
    d_rl, turn_rl, first_rl, last_rl = _leg(xy, path_rl)
    d_lf, turn_lf, first_lf, _ = _leg(xy, path_lf)
    into_l = robot_heading_rad if last_rl is None else last_rl
    turn_before = turn_rl + (
        0.0 if first_rl is None else abs(wrap_angle(first_rl - robot_heading_rad))
    )
    turn_after = turn_lf + (0.0 if first_lf is None else abs(wrap_angle(first_lf - into_l)))
    columns = _assemble(
        xy[r],
        robot_heading_rad,
        xy[lm],
        into_l,
        xy[[f]],
        np.array([d_rl]),
        np.array([d_lf]),
        np.array([dist_rf_m]),
        np.array([turn_before]),
        np.array([turn_after]),
        np.array([f == lm]),
        np.array([f == r]),
        way_past_figure(xy, r, robot_heading_rad)[[f]],
    )
    return columns[0]


def batch_features(
    graph: GroundingGraph,
    robot_node: int,
    robot_heading_rad: float,
    landmark_tree: ShortestPathTree,
    robot_dist_m: np.ndarray,
) -> np.ndarray:
    """Features (n, N_FEATURES) for every node as the figure, for one landmark.

    ``landmark_tree`` is ``shortest_path_tree(graph, landmark)``; ``robot_dist_m (n,)`` the
    robot tree's distances. Rows of unreachable figures are finite but meaningless.
    """
    return landmarks_features(graph, robot_node, robot_heading_rad, [landmark_tree], robot_dist_m)[
        0
    ]


def landmarks_features(
    graph: GroundingGraph,
    robot_node: int,
    robot_heading_rad: float,
    landmark_trees: list[ShortestPathTree] | ShortestPathForest,
    robot_dist_m: np.ndarray,
) -> np.ndarray:
    """``batch_features`` for several landmarks at once: (L, n, N_FEATURES) for L landmark
    trees (or their ``ShortestPathForest``). ``_assemble``'s numbers to the bit, the
    pair-wise arithmetic compiled (``feature_kernels.pair_features``)."""
    xy, r = graph.xy_m, robot_node
    trees = landmark_trees
    forest = trees if isinstance(trees, ShortestPathForest) else ShortestPathForest.of(trees)
    sources, first = forest.sources, forest.first
    into_l, turn_before = _robot_legs(xy, r, robot_heading_rad, forest)
    out = xy[np.where(first >= 0, first, sources[:, None])] - xy[sources][:, None, :]
    lf_norm = np.hypot(xy[:, 0] - xy[sources, 0][:, None], xy[:, 1] - xy[sources, 1][:, None])
    d_lf_finite = np.where(np.isfinite(forest.dist_m), forest.dist_m, 1e3)
    heading = np.array([math.cos(robot_heading_rad), math.sin(robot_heading_rad)])
    rl_unit, rl_norm = _unit(xy[sources] - xy[r])
    apart = rl_norm > 1e-9
    u_rl = np.where(apart[:, None], rl_unit, heading)
    landmark_rows = np.stack(
        [into_l, np.cos(into_l), np.sin(into_l), forest.dist_m[:, r], rl_norm, turn_before]
        + [u_rl[:, 0], u_rl[:, 1], np.where(apart, _dot(u_rl, heading), 0.0)],
        axis=1,
    )
    rf = _dot(_unit(xy - xy[r])[0], heading), np.nan_to_num(robot_dist_m, posinf=1e3)
    figure_rows = np.stack([*rf, way_past_figure(xy, r, robot_heading_rad)], axis=1)
    pairs = np.arctan2(out[..., 1], out[..., 0]), lf_norm, np.exp(-((lf_norm / 4.0) ** 2))
    log_after = np.log1p(np.minimum(d_lf_finite, 1e3) / 2.0)
    forest_arrays = (sources, first, forest.turn_rad, forest.dist_m)
    return pair_features(xy, *forest_arrays, *pairs, log_after, landmark_rows, figure_rows, r)


def _robot_legs(
    xy: np.ndarray,
    r: int,
    heading_rad: float,
    forest: ShortestPathForest,
) -> tuple[np.ndarray, np.ndarray]:
    """``_robot_leg`` of every landmark tree of the forest (L,) each: the same float
    operations (``math.atan2`` of the same differences, one wrap and one ``+`` each), so
    the same values to the bit."""
    sources, turn = forest.sources, forest.turn_rad
    step_r = xy[forest.prev[:, r]] - xy[r]  # at a landmark that is the robot's node: unused
    last = xy[sources] - xy[forest.first[:, r]]
    into = np.array(list(map(math.atan2, last[:, 1].tolist(), last[:, 0].tolist())))
    out = np.array(list(map(math.atan2, step_r[:, 1].tolist(), step_r[:, 0].tolist())))
    turn_r = turn[:, r] + np.abs(wrap_angle(out - heading_rad))
    at_robot = sources == r
    return np.where(at_robot, heading_rad, into), np.where(at_robot, 0.0, turn_r)


def _robot_leg(
    xy: np.ndarray, r: int, heading_rad: float, tree: ShortestPathTree
) -> tuple[float, float]:
    """Direction into the landmark and Σ|turn| of the robot→landmark leg, which is the
    landmark tree's path to the robot walked backwards."""
    if r == tree.source:
        return heading_rad, 0.0
    step_r = xy[tree.prev[r]] - xy[r]
    last = xy[tree.source] - xy[tree.first[r]]
    return math.atan2(last[1], last[0]), float(tree.turn_rad[r]) + abs(
        wrap_angle(math.atan2(step_r[1], step_r[0]) - heading_rad)
    )


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors of v (..., 2) and their norms (...); zero vectors stay zero."""
    norm = np.hypot(v[..., 0], v[..., 1])
    return v / np.maximum(norm, 1e-9)[..., None], norm


def _dot(v: np.ndarray, u: np.ndarray) -> np.ndarray:
    """v (..., 2) · u (2,) as one (rows, 2) @ (2,) product: batched over a 3-d array,
    matmul rounds some rows differently (the features must not change: training uses them)."""
    return (v.reshape(-1, 2) @ u).reshape(v.shape[:-1])


def _assemble(
    xy_r: np.ndarray,
    heading_r: float,
    xy_l: np.ndarray,
    into_l: np.ndarray | float,
    xy_f: np.ndarray,
    d_rl: np.ndarray,
    d_lf: np.ndarray,
    d_rf: np.ndarray,
    turn_before: np.ndarray,
    turn_after: np.ndarray,
    f_is_l: np.ndarray,
    f_is_r: np.ndarray,
    way_past_m: np.ndarray,
) -> np.ndarray:
    """The features (..., N_FEATURES) from path quantities (metres, radians) that broadcast
    together (a landmark's along one axis, a figure's along another): the robot's position
    ``xy_r (2,)`` and heading, the landmark ``xy_l (..., 2)``, the direction into it
    ``into_l``, the figure ``xy_f (..., 2)`` and how far the way ahead goes on past it
    ``way_past_m`` (``way_past_figure``). Each is computed at its own shape, then broadcast."""

    def length(v: np.ndarray, low: float = 0.0) -> np.ndarray:
        scaled = v / _LENGTH_M  # NaN counts as 0, ±inf are clipped (no nan_to_num: cheaper)
        return np.clip(np.where(scaled == scaled, scaled, 0.0), low, _MAX_SCALED)

    heading = np.array([math.cos(heading_r), math.sin(heading_r)])
    rl_unit, rl_norm = _unit(xy_l - xy_r)
    apart = rl_norm > 1e-9
    u_rl = np.where(apart[..., None], rl_unit, heading)  # the heading when robot = landmark
    lf = xy_f - xy_l
    lf_unit, lf_norm = _unit(lf)
    rf_unit, _ = _unit(xy_f - xy_r)
    into_l = np.asarray(into_l, dtype=float)
    into = np.stack([np.cos(into_l), np.sin(into_l)], axis=-1)
    along = np.sum(lf * u_rl, axis=-1)
    across = np.abs(lf[..., 1] * u_rl[..., 0] - lf[..., 0] * u_rl[..., 1])
    d_lf_finite = np.where(np.isfinite(d_lf), d_lf, 1e3)
    columns = [
        length(d_rl),
        length(d_lf),
        np.log1p(np.minimum(d_lf_finite, 1e3) / 2.0),
        length(lf_norm),
        np.exp(-((lf_norm / 4.0) ** 2)),
        length(rl_norm),
        np.clip(turn_before / math.pi, 0.0, 4.0),
        np.clip(turn_after / math.pi, 0.0, 4.0),
        np.sum(lf_unit * into, axis=-1),
        np.where(d_lf_finite > 1e-9, lf_norm / np.maximum(d_lf_finite, 1e-9), 1.0),
        _dot(rf_unit, heading),
        np.where(apart, _dot(u_rl, heading), 0.0),
        np.clip(along / _LENGTH_M, -3.0, 3.0),
        np.clip(across / _LENGTH_M, 0.0, 3.0),
        length(d_rl + d_lf_finite - np.nan_to_num(d_rf, posinf=1e3)),
        length(d_lf_finite - d_rl, low=-_MAX_SCALED),
        f_is_l,
        f_is_r,
        np.clip(way_past_m / _LENGTH_M, -1.0, 3.0),
    ]
    shape = np.broadcast_shapes(*(np.shape(c) for c in columns))
    result = np.empty((*shape, N_FEATURES))
    result[..., 0] = 1.0
    for k, values in enumerate(columns, start=1):
        result[..., k] = values
    return result

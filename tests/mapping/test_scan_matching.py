"""Scan matching: known transforms recovered, branch and bound == exhaustive search,
covariance shape, rejection of wrong priors, clear errors, and real ACES scans."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.config import MatcherSettings
from core.errors import ConfigError, SemanticMapsError
from core.mapping.local_maps import LocalMap, build_local_map
from core.mapping.scan_matching import ScanMatcher, ScanMatchingError, exhaustive_match
from core.se2 import between, compose, wrap_angle

DATA = Path(__file__).resolve().parents[1] / "data"
# denser queries and a stricter acceptance than the engine's defaults (500 points, 0.45):
# these tests were calibrated with them
FINE = MatcherSettings(max_query_points=1000, min_score=0.5)
BEAMS_RAD = np.radians(np.arange(-90.0, 90.5, 0.5))
# an L-shaped room (10 x 8 m with a 5 x 4 m corner cut out) and a pillar, as wall segments
L_ROOM = [
    ((0, 0), (10, 0)),
    ((10, 0), (10, 4)),
    ((10, 4), (5, 4)),
    ((5, 4), (5, 8)),
    ((5, 8), (0, 8)),
    ((0, 8), (0, 0)),
    ((2, 2), (2.6, 2)),
    ((2.6, 2), (2.6, 2.6)),
    ((2.6, 2.6), (2, 2.6)),
    ((2, 2.6), (2, 2)),
]
CORRIDOR = [((-30, -1), (30, -1)), ((-30, 1), (30, 1))]


def cast(
    segments: list, T_world_base: np.ndarray, noise_m: float, rng: np.random.Generator
) -> np.ndarray:
    """A tiny ray caster: ranges (beams,) from a base pose to the nearest wall, NaN if none."""
    x, y, theta = T_world_base
    d = np.stack([np.cos(theta + BEAMS_RAD), np.sin(theta + BEAMS_RAD)], axis=1)
    best = np.full(len(BEAMS_RAD), np.inf)
    for (ax, ay), (bx, by) in segments:
        e = np.array([bx - ax, by - ay])
        w = np.array([ax - x, ay - y])
        denom = d[:, 0] * (-e[1]) - d[:, 1] * (-e[0])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[0] * (-e[1]) - w[1] * (-e[0])) / denom
            s = (d[:, 0] * w[1] - d[:, 1] * w[0]) / denom
        hit = (np.abs(denom) > 1e-12) & (t > 0) & (s >= 0) & (s <= 1)
        best = np.where(hit & (t < best), t, best)
    ranges = best + rng.normal(0.0, noise_m, best.shape)
    return np.where(np.isfinite(best) & (best < 25.0), ranges, np.nan)


def node_map(
    segments: list, T_world_node: np.ndarray, rng: np.random.Generator, noise_m: float = 0.01
) -> LocalMap:
    """Scans from three poses around a node, in the node frame."""
    scans = []
    for T_node_base in ([0.0, 0.0, 0.0], [0.4, 0.1, 0.2], [-0.3, -0.2, -0.3]):
        T_world_base = compose(T_world_node, T_node_base)
        scans.append((cast(segments, T_world_base, noise_m, rng), T_node_base))
    return build_local_map(scans, BEAMS_RAD, (0.0, 0.0, 0.0), max_range_m=25.0)


def pose_error(actual: np.ndarray, expected: np.ndarray) -> tuple[float, float]:
    return (
        float(np.hypot(*(actual[:2] - expected[:2]))),
        abs(float(wrap_angle(actual[2] - expected[2]))),
    )


@pytest.fixture(scope="module")
def l_room_pair() -> tuple[LocalMap, LocalMap, np.ndarray]:
    rng = np.random.default_rng(7)
    T_world_a, T_world_b = np.array([3.0, 1.5, 0.3]), np.array([4.1, 2.2, 0.75])
    return (
        node_map(L_ROOM, T_world_a, rng),
        node_map(L_ROOM, T_world_b, rng),
        between(T_world_a, T_world_b),
    )


@pytest.mark.parametrize("prior_error", [(0.0, 0.0, 0.0), (0.35, -0.4, 0.12), (-0.6, 0.5, -0.2)])
def test_recovers_a_known_transform(l_room_pair, prior_error) -> None:
    reference, query, T_a_b = l_room_pair
    prior = T_a_b + np.array(prior_error)
    result = ScanMatcher(FINE).match(reference, query, prior, window=(0.8, 0.8, 0.3))
    distance_m, angle_rad = pose_error(result.pose, T_a_b)
    assert distance_m <= 2 * 0.05
    assert angle_rad <= 1.5 * result.angular_step_rad
    assert result.score > 0.8 and result.accepted


def test_branch_and_bound_equals_exhaustive_on_a_room(l_room_pair) -> None:
    reference, query, T_a_b = l_room_pair
    config = MatcherSettings(angular_step_rad=0.01, max_query_points=300)
    prior = T_a_b + np.array([0.2, -0.15, 0.04])
    fast = ScanMatcher(config).match(reference, query, prior, (0.4, 0.3, 0.06))
    slow = exhaustive_match(reference, query, prior, (0.4, 0.3, 0.06), config)
    assert np.array_equal(fast.pose, slow.pose) and fast.score == slow.score
    assert fast.evaluated < slow.evaluated / 3
    assert np.array_equal(fast.covariance, slow.covariance)


point_sets = st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=12, max_size=60)
offsets = st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-0.2, 0.2))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    point_sets,
    offsets,
    st.integers(0, 3),
    st.sampled_from([1, 2, 4, 7]),
    st.sampled_from([None, 0.02, 0.1]),
)
def test_branch_and_bound_equals_exhaustive_search(
    points, offset, levels_seed, levels, heading_sigma
) -> None:
    rng = np.random.default_rng(levels_seed)
    reference_points = np.array(points)
    c, s = math.cos(offset[2]), math.sin(offset[2])
    query_points = (reference_points - offset[:2]) @ np.array([[c, -s], [s, c]])
    query_points += rng.normal(0.0, 0.03, query_points.shape)
    reference, query = LocalMap(reference_points), LocalMap(query_points)
    config = MatcherSettings(
        angular_step_rad=0.05, levels=levels, min_points=1, max_query_points=None
    )
    window = (0.35, 0.25, 0.15)
    fast = ScanMatcher(config).match(reference, query, (0.0, 0.0, 0.0), window, heading_sigma)
    slow = exhaustive_match(reference, query, (0.0, 0.0, 0.0), window, config, heading_sigma)
    assert np.array_equal(fast.pose, slow.pose)
    assert fast.score == slow.score


def test_a_heading_prior_breaks_a_round_hall_tie_toward_the_prediction() -> None:
    """A ring of points scores nearly the same at every heading: without a prior the best
    heading is wherever quantization puts it; with one, the predicted heading wins, and the
    score reported is the match's own."""
    angles = np.linspace(0.0, 2 * math.pi, 720, endpoint=False)
    ring = LocalMap(3.0 * np.column_stack([np.cos(angles), np.sin(angles)]))
    config = MatcherSettings(angular_step_rad=0.01, max_query_points=None)
    prior, window = (0.0, 0.0, 0.4), (0.2, 0.2, 0.3)
    plain = ScanMatcher(config).match(ring, ring, prior, window)
    with_prior = ScanMatcher(config).match(ring, ring, prior, window, heading_sigma_rad=0.15)
    assert abs(plain.pose[2] - 0.4) > 0.05
    assert with_prior.pose[2] == pytest.approx(0.4, abs=0.011)
    assert with_prior.score == pytest.approx(plain.score, abs=0.01)
    assert np.hypot(*with_prior.pose[:2]) < 1e-9


def test_covariance_is_positive_definite_and_long_along_a_corridor() -> None:
    rng = np.random.default_rng(3)
    T_world_a, T_world_b = np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.1, 0.05])
    reference, query = node_map(CORRIDOR, T_world_a, rng), node_map(CORRIDOR, T_world_b, rng)
    result = ScanMatcher(FINE).match(
        reference, query, between(T_world_a, T_world_b), (0.5, 0.5, 0.1)
    )
    covariance = result.covariance
    assert np.allclose(covariance, covariance.T)
    assert np.linalg.eigvalsh(covariance).min() > 0.0
    assert covariance[0, 0] > 5.0 * covariance[1, 1]  # x runs along the corridor


def test_covariance_of_a_room_match_is_tight(l_room_pair) -> None:
    reference, query, T_a_b = l_room_pair
    result = ScanMatcher(FINE).match(reference, query, T_a_b, (0.3, 0.3, 0.1))
    sigmas = np.sqrt(np.diag(result.covariance))
    assert np.all(sigmas[:2] < 0.06) and sigmas[2] < math.radians(1.5)
    assert np.all(sigmas[:2] >= 0.05 / math.sqrt(12) - 1e-12)  # the quantization floor


def test_a_match_without_covariance_finds_the_same_pose_and_score(l_room_pair) -> None:
    reference, query, truth = l_room_pair
    matcher, window = ScanMatcher(), (0.3, 0.3, 0.1)
    full = matcher.match(reference, query, truth + [0.1, -0.1, 0.03], window)
    lean = matcher.match(reference, query, truth + [0.1, -0.1, 0.03], window, None, False)
    assert np.array_equal(full.pose, lean.pose) and full.score == lean.score
    assert np.all(np.isnan(lean.covariance)) and np.all(np.isfinite(full.covariance))
    # the covariance added later is the one the full match gives, bit for bit
    later = matcher.with_covariance(reference, query, lean)
    assert later.covariance.tobytes() == full.covariance.tobytes()
    assert np.array_equal(later.pose, full.pose) and not later.covariance.flags.writeable


def test_a_prior_far_outside_the_window_scores_low(l_room_pair) -> None:
    reference, query, T_a_b = l_room_pair
    prior = T_a_b + np.array([3.0, -2.5, 1.2])
    result = ScanMatcher(FINE).match(reference, query, prior, (0.5, 0.5, 0.1))
    assert result.score < 0.35 and not result.accepted


def test_a_wide_window_finds_a_large_drift(l_room_pair) -> None:
    reference, query, T_a_b = l_room_pair
    prior = compose(T_a_b, (2.5, -1.5, 1.0))
    config = MatcherSettings(max_query_points=250)
    result = ScanMatcher(config).match(reference, query, prior, (4.0, 4.0, math.pi))
    distance_m, angle_rad = pose_error(result.pose, T_a_b)
    assert distance_m <= 0.1 and angle_rad <= 2 * result.angular_step_rad


def test_empty_and_degenerate_inputs_raise_a_project_error(l_room_pair) -> None:
    reference, _, _ = l_room_pair
    matcher = ScanMatcher(FINE)
    with pytest.raises(ScanMatchingError, match="query local map has 0 points"):
        matcher.match(reference, LocalMap(np.zeros((0, 2))), (0, 0, 0), (1, 1, 0.1))
    with pytest.raises(ScanMatchingError, match="reference local map has 3 points"):
        matcher.match(LocalMap(np.ones((3, 2))), reference, (0, 0, 0), (1, 1, 0.1))
    with pytest.raises(ScanMatchingError, match="origin"):
        matcher.match(reference, LocalMap(np.zeros((20, 2))), (0, 0, 0), (1, 1, 0.1))
    with pytest.raises(ScanMatchingError, match="window"):
        matcher.match(reference, reference, (0, 0, 0), (-1, 1, 0.1))
    assert issubclass(ScanMatchingError, SemanticMapsError)


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ({"resolution_m": 0.0}, "matcher.resolution_m must be positive"),
        ({"covariance_temperature": -1.0}, "matcher.covariance_temperature must be positive"),
        ({"levels": 0}, "levels and point counts must be >= 1"),
        ({"max_query_points": 5}, "max_query_points must be >= matcher.min_points"),
        ({"angular_step_rad": 0.0}, "matcher.angular_step_rad must be positive"),
    ],
)
def test_invalid_matcher_settings_are_a_config_error(bad: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        MatcherSettings(**bad)


def test_one_matcher_config_with_the_engines_effective_defaults() -> None:
    settings = MatcherSettings()
    assert (settings.min_score, settings.max_query_points) == (0.45, 500)
    assert (settings.resolution_m, settings.sigma_m, settings.levels) == (0.05, 0.1, 7)
    assert ScanMatcher().config == settings
    assert MatcherSettings(max_query_points=None, min_points=1).max_query_points is None


def read_flaser(path: Path) -> dict[float, tuple[np.ndarray, np.ndarray]]:
    """ipc timestamp -> (ranges (n,), odometry pose (3,)) of each FLASER line."""
    scans = {}
    for line in path.read_text().splitlines():
        tokens = line.split()
        if tokens[:1] == ["FLASER"]:
            n = int(tokens[1])
            odom = np.array(tokens[n + 5 : n + 8], dtype=float)
            scans[round(float(tokens[n + 8]), 6)] = (np.array(tokens[2 : 2 + n], float), odom)
    return scans


@pytest.mark.skipif(not (DATA / "aces_head.relations").exists(), reason="no ACES excerpt")
def test_real_aces_scans_match_the_ground_truth_relations() -> None:
    scans = read_flaser(DATA / "aces_head.clf")
    beams_rad = np.radians(np.arange(-90.0, 90.0, 1.0))
    matcher = ScanMatcher(FINE)
    match_errors, odom_errors = [], []
    for line in (DATA / "aces_head.relations").read_text().splitlines():
        t1, t2, dx, dy, _, _, _, dyaw = (float(v) for v in line.split())
        if round(t1, 6) not in scans or round(t2, 6) not in scans:
            continue
        (ranges_1, odom_1), (ranges_2, odom_2) = scans[round(t1, 6)], scans[round(t2, 6)]
        maps = [
            build_local_map([(r, (0, 0, 0))], beams_rad, (0, 0, 0), max_range_m=49.0)
            for r in (ranges_1, ranges_2)
        ]
        odom_delta = between(odom_1, odom_2)
        result = matcher.match(maps[0], maps[1], odom_delta, (0.5, 0.5, 0.2))
        match_errors.append(pose_error(result.pose, np.array([dx, dy, dyaw])))
        odom_errors.append(pose_error(odom_delta, np.array([dx, dy, dyaw])))
    match_errors, odom_errors = np.array(match_errors), np.array(odom_errors)
    assert len(match_errors) >= 5
    assert match_errors[:, 0].max() < 0.15 and match_errors[:, 1].max() < math.radians(1.5)
    assert match_errors[:, 1].mean() < odom_errors[:, 1].mean()


def test_ties_go_to_the_same_pose_as_the_exhaustive_search(l_room_pair) -> None:
    reference, query, T_a_b = l_room_pair
    far_prior = T_a_b + np.array([40.0, 0.0, 0.0])  # every pose of the window scores 0
    config = MatcherSettings(angular_step_rad=0.02, max_query_points=1000)
    fast = ScanMatcher(config).match(reference, query, far_prior, (0.3, 0.2, 0.1))
    slow = exhaustive_match(reference, query, far_prior, (0.3, 0.2, 0.1), config)
    assert fast.score == slow.score == 0.0
    assert np.array_equal(fast.pose, slow.pose)
    assert fast.pose == pytest.approx(far_prior + np.array([-0.3, -0.2, -0.1]))

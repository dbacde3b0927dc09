"""Evaluation: ATE alignment, revisit events, path lengths, relation error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.evaluation.metrics import (
    all_pairs_path_lengths,
    ate_rmse,
    relation_error,
    rigid_alignment,
    true_revisits,
)


def test_ate_ignores_a_rigid_motion_and_measures_the_rest() -> None:
    truth = np.random.default_rng(0).uniform(-20, 20, (50, 2))
    angle = 0.7
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    moved = truth @ rotation.T + [5.0, -3.0]
    assert ate_rmse(moved, truth) == pytest.approx(0.0, abs=1e-9)
    R, t = rigid_alignment(moved, truth)
    np.testing.assert_allclose(moved @ R.T + t, truth, atol=1e-9)
    noisy = moved + np.tile([[0.3, 0.0], [-0.3, 0.0]], (25, 1))
    assert ate_rmse(noisy, truth) == pytest.approx(0.3, rel=0.05)


def test_revisits_group_into_events() -> None:
    out_and_back = np.array(
        [[x, 0.0] for x in range(0, 40, 2)] + [[x, 1.0] for x in range(38, -2, -2)]
    )
    events = true_revisits(out_and_back, np.ones(len(out_and_back), dtype=bool), min_gap=8)
    assert len(events) == 1  # the whole way back is one return
    assert events[0].later[0] > 20 and 0 in events[0].earlier


def test_path_lengths_through_a_graph() -> None:
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    lengths = all_pairs_path_lengths(xy, [(0, 1), (1, 2)])
    assert lengths[0, 2] == pytest.approx(7.0)
    assert all_pairs_path_lengths(xy, [(0, 1), (1, 2), (0, 2)])[0, 2] == pytest.approx(5.0)


def test_relation_error_of_a_known_offset() -> None:
    poses = {0.0: np.zeros(3), 1.0: np.array([1.0, 0.0, 0.0])}
    error = relation_error(poses, [(0.0, 1.0, np.array([1.1, 0.0, math.radians(2)]))])
    assert error["trans_mean_m"] == pytest.approx(0.1, abs=1e-3)
    assert error["rot_mean_deg"] == pytest.approx(2.0, abs=1e-6)
    assert relation_error(poses, [(5.0, 6.0, np.zeros(3))]) == {}

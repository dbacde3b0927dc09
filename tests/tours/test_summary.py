"""What a tour summary holds: counts, duration, distance, ground truth (text: tests/cli)."""

from __future__ import annotations

from pathlib import Path

import pytest

from core.tours.summary import summarize_tour


def test_summary_counts_and_extents(square_tour: Path) -> None:
    summary = summarize_tour(square_tour)
    assert summary.counts == {
        "odometry": 41,
        "scan": 41,
        "utterance": 2,
        "true_pose": 41,
        "true_relation": 0,
    }
    assert summary.duration_s == pytest.approx(40.0)
    assert summary.distance_m == pytest.approx(40.0)
    assert summary.true_distance_m == pytest.approx(40.0)
    assert summary.anticipatory_utterances == 1
    assert summary.has_ground_truth
    assert summary.ground_truth_parts() == ["41 true poses", "1 regions", "2 utterance meanings"]

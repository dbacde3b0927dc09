"""What `tour info` reports: counts, duration, distance, ground truth."""

from __future__ import annotations

from pathlib import Path

import pytest

from core.tours.summary import format_summary, summarize_tour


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


def test_formatted_summary_has_one_fact_a_line(square_tour: Path) -> None:
    lines = format_summary(summarize_tour(square_tour)).splitlines()
    for expected in [
        "tour: square",
        "scans: 41",
        "odometry: 41",
        "utterances: 2",
        "duration: 40.0 s (0.7 min)",
        "distance travelled: 40.0 m (odometry)",
        "anticipatory utterances: 1",
        "ground truth: yes (41 true poses, 1 regions, 2 utterance meanings)",
    ]:
        assert expected in lines

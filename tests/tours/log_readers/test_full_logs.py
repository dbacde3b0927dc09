"""Counts on the full real logs; skipped where the shared datasets folder is absent."""

from pathlib import Path

import pytest

from core.tours.log_readers import convert_log

DATASETS = Path("/work/shared/datasets")
pytestmark = pytest.mark.skipif(not DATASETS.exists(), reason="needs /work/shared/datasets")


def test_full_aces_scans_odometry_and_all_relations_matched(tmp_path):
    report = convert_log(DATASETS / "aces" / "aces.clf", tmp_path / "aces.jsonl.gz")
    assert (report.scans, report.odometry) == (7374, 7375)
    assert (report.relations_matched, report.relations_unmatched) == (1279, 0)
    assert report.true_relations == 1279
    assert report.clamped == 0 and report.malformed_skipped == 0


def test_full_intel_counts_with_reordering(tmp_path):
    report = convert_log(DATASETS / "intel" / "intel.clf", tmp_path / "intel.jsonl.gz")
    assert (report.scans, report.odometry) == (13631, 26915)
    assert report.clamped == 0  # every backward step (<= 0.90 s) fits the 2 s window
    assert report.skipped_lines == (("#", 9),)

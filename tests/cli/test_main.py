"""The command line: output of `tour info`, and one clear line for every error."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli.main import main


def test_tour_info_prints_counts(square_tour: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["tour", "info", str(square_tour)]) == 0
    out = capsys.readouterr().out
    assert "scans: 41" in out and "utterances: 2" in out and "ground truth: yes" in out


def test_unknown_tour_is_one_line_and_exit_2(capsys: pytest.CaptureFixture) -> None:
    assert main(["tour", "info", "no_such_tour"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("semantic-maps: error: no tour file or sample tour named 'no_such_tour'")


def test_malformed_tour_error_names_the_line(
    tmp_path: Path, square_tour: Path, capsys: pytest.CaptureFixture
) -> None:
    import gzip

    lines = gzip.open(square_tour, "rt").read().splitlines()
    index = [i for i, line in enumerate(lines) if '"type":"odometry"' in line][2]
    lines[index] = lines[index].replace('"x":', '"x":"oops","_":')
    bad = tmp_path / "bad.jsonl"
    bad.write_text("\n".join(lines) + "\n")
    assert main(["tour", "info", str(bad)]) == 2
    assert (
        f"{bad}:{index + 1}: odometry: x: Input should be a valid number" in capsys.readouterr().err
    )


def test_schema_to_stdout(capsys: pytest.CaptureFixture) -> None:
    assert main(["schema", "--out", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["title"] == "semantic-maps-tour v1 line"


DATA = Path(__file__).resolve().parents[1] / "data"


def test_convert_reports_counts(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    excerpt = next(DATA.glob("aces*.clf"))
    out = tmp_path / "aces.jsonl.gz"
    assert main(["convert", str(excerpt), str(out)]) == 0
    printed = capsys.readouterr().out
    assert "scans: 173" in printed and f"wrote {out}" in printed
    assert main(["tour", "info", str(out)]) == 0
    assert "scans: 173" in capsys.readouterr().out


def test_convert_takes_a_corrected_log_as_reference(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "intel.jsonl.gz"
    raw, corrected = DATA / "intel_head260.clf.gz", DATA / "intel_corrected_head.log.gz"
    assert main(["convert", str(raw), str(out), "--reference", str(corrected)]) == 0
    printed = capsys.readouterr().out
    assert "true poses: 10" in printed and "references unmatched: 0" in printed
    assert main(["tour", "info", str(out)]) == 0
    assert "true_poses: 10" in capsys.readouterr().out


def test_convert_bad_log_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    bad = tmp_path / "bad.clf"
    bad.write_text("FLASER 3 1 2\n")
    assert main(["convert", str(bad), str(tmp_path / "out.jsonl")]) == 2
    assert capsys.readouterr().err == (
        f"semantic-maps: error: {bad}:1: FLASER: 4 tokens, expected 14 for 3 ranges\n"
    )

"""The text of `tour info` and `tour drift`, and `schema --protocol`."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli.main import main
from app.cli.tours import format_revisits, format_summary
from app.session.protocol import protocol_json_schema
from core.tours.revisits import Revisit
from core.tours.summary import summarize_tour


def test_formatted_summary_has_one_fact_a_line(square_tour: Path) -> None:
    lines = format_summary(summarize_tour(square_tour)).splitlines()
    assert lines[:2] == ["tour: square", f"file: {square_tour} (0.00 MB)"]
    for expected in [
        "description: a 40 m square walk",
        "source: test; license: CC0-1.0",
        "scans: 41",
        "odometry: 41",
        "utterances: 2",
        "true_poses: 41",
        "true_relations: 0",
        "duration: 40.0 s (0.7 min)",
        "distance travelled: 40.0 m (odometry)",
        "true distance: 40.0 m",
        "laser: 3 beams from -90.0 deg, 60.000 deg apart, range_max 30 m",
        "anticipatory utterances: 1",
    ]:
        assert expected in lines
    assert lines[-1] == "ground truth: yes (41 true poses, 1 regions, 2 utterance meanings)"
    assert not any(line.startswith("node spacing") for line in lines)


def test_tour_info_prints_the_formatted_summary(
    square_tour: Path, capsys: pytest.CaptureFixture
) -> None:
    assert main(["tour", "info", str(square_tour)]) == 0
    assert capsys.readouterr().out == format_summary(summarize_tour(square_tour)) + "\n"


def test_revisits_table_has_a_line_per_revisit() -> None:
    revisit = Revisit(
        earlier_scan=260,
        later_scan=1054,
        earlier_t=52.0,
        later_t=210.8,
        travelled_m=173.9,
        true_gap_m=0.4,
        relative_error_m=23.891,
        relative_error_deg=57.12,
        absolute_error_m=31.17,
    )
    lines = format_revisits([revisit, revisit]).splitlines()
    assert lines[0].startswith("earlier scan  later scan  t_later[s]  travelled[m]")
    assert (
        lines[1:]
        == [
            "         260        1054       210.8         173.9       23.89 m     57.1 deg"
            "                  31.17"
        ]
        * 2
    )
    assert format_revisits([]) == "no revisits: the true path never returns to an earlier place"


def test_schema_protocol_writes_the_protocol_schema(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "protocol.json"
    assert main(["schema", "--protocol", "--out", str(out)]) == 0
    assert json.loads(out.read_text(encoding="utf-8")) == protocol_json_schema()
    assert capsys.readouterr().out == f"wrote {out}\n"
    assert main(["schema", "--protocol", "--out", "-"]) == 0
    assert json.loads(capsys.readouterr().out) == protocol_json_schema()


def test_schema_protocol_defaults_to_docs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    (tmp_path / "docs").mkdir()
    monkeypatch.chdir(tmp_path)
    assert main(["schema", "--protocol"]) == 0
    written = tmp_path / "docs" / "protocol.schema.json"
    assert json.loads(written.read_text(encoding="utf-8")) == protocol_json_schema()
    assert main(["schema"]) == 0
    tour_schema = json.loads((tmp_path / "docs" / "tour_format.schema.json").read_text())
    assert tour_schema["title"] == "semantic-maps-tour v1 line"
    assert capsys.readouterr().out.splitlines() == [
        "wrote docs/protocol.schema.json",
        "wrote docs/tour_format.schema.json",
    ]

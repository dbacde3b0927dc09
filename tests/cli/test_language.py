"""The language commands: `parse`, `eval-parser` and `train-grounding` print what core returns."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli.language import format_fit, format_parse
from app.cli.main import main
from core.language.grounding import load_default
from core.language.parser import parse
from core.language.training.fitting import GroundingFit


def test_parse_prints_clauses_and_exits_0(capsys: pytest.CaptureFixture) -> None:
    assert main(["parse", "the", "lab", "is", "down", "the", "hall"]) == 0
    assert capsys.readouterr().out == (
        "understood: 1 clause(s)\n  allocentric: lab (type lab) down hallway (type hallway)\n"
    )


def test_parse_json_and_a_refusal_exit_1(capsys: pytest.CaptureFixture) -> None:
    assert main(["parse", "--json", "purple monkey dishwasher"]) == 1
    payload = json.loads(capsys.readouterr().out)
    assert payload["understood"] is False and payload["clauses"] == []
    assert payload["reason"].startswith("cannot read 'purple monkey dishwasher': not a place")


def test_format_parse_marks_egocentric_clauses_and_hints() -> None:
    text = format_parse(parse("this is the kitchen and there is a gym down the hall"))
    assert text.splitlines() == [
        "understood: 2 clause(s)",
        "  egocentric: here is kitchen (type kitchen)",
        "  allocentric: gym (type gym) down hallway (type hallway), anticipatory hint",
    ]
    assert format_parse(parse("turn left")).startswith("not understood: cannot read 'turn left'")


def test_eval_parser_prints_both_levels(capsys: pytest.CaptureFixture) -> None:
    assert main(["eval-parser"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1:3] == ["sentence level:", "annotated SDCs: 2590"]
    assert "relation: precision 1.000 recall 0.021 F1 0.042 (13 hits)" in lines
    assert lines[-3].startswith("phrase level: 602 SDCs with a supported relation")
    assert lines[-2] == "  relation: precision 1.000 recall 0.839 F1 0.912 (505 hits)"


def test_eval_parser_missing_folder_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert main(["eval-parser", "--corpus", str(tmp_path / "absent")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.endswith("absent: no such corpus folder\n")


def test_format_fit_lists_relations_then_all() -> None:
    fit = GroundingFit(
        model=load_default(),
        seed=3,
        train_examples=100,
        held_out_examples=30,
        held_out_world="offices",
        held_out_counts={"down": 10, "near": 20, "all": 30},
        model_accuracy={"down": 0.9, "near": 0.8, "all": 0.8333},
        distance_only_accuracy={"down": 0.5, "near": 0.75, "all": 0.6667},
        human_accuracy={"model": None, "distance_only": None},
    )
    assert format_fit(fit, Path("w.json")).splitlines() == [
        "grounding corpus (seed 3): 100 training examples, 30 held out (world 'offices')",
        "relation           n   model  distance-only",
        "down              10   0.900          0.500",
        "near              20   0.800          0.750",
        "all               30   0.833          0.667",
        "weights written to w.json",
    ]

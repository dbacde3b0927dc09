"""The Stata route-direction corpus: reader counts on the copied files, parser scores."""

from __future__ import annotations

import shutil
from collections import Counter
from pathlib import Path

import pytest

from core.errors import SemanticMapsError
from core.language.stata_corpus import (
    AnnotatedSDC,
    CorpusError,
    default_corpus_dir,
    evaluate_parser,
    format_scores,
    landmarks_match,
    main_eval,
    read_corpus,
    read_leniently,
)

FLOOR8 = "Direction understanding subjects Floor 8 (Final).ods"
FLOOR1 = "Direction understanding subjects Floor 1 (Final).ods"


@pytest.fixture(scope="module")
def corpus() -> list[AnnotatedSDC]:
    return read_corpus(default_corpus_dir())


def test_counts_per_floor(corpus: list[AnnotatedSDC]) -> None:
    sdcs = Counter(sdc.source for sdc in corpus)
    directions = Counter(
        source for source, _, _ in {(s.source, s.subject, s.route) for s in corpus}
    )
    assert sdcs == {FLOOR8: 1533, FLOOR1: 1057}
    assert directions == {FLOOR8: 150, FLOOR1: 150}
    assert {sdc.subject for sdc in corpus} == set(range(15))


def test_first_direction_spans(corpus: list[AnnotatedSDC]) -> None:
    first = [
        sdc
        for sdc in corpus
        if sdc.source == FLOOR8 and sdc.subject == 0 and sdc.route == "R17 to R5"
    ]
    assert first[0].text.startswith("With your back to the windows, walk straight through")
    assert (first[0].relation, first[0].landmark, first[0].figure) == (
        "With your back to",
        "the windows",
        "",
    )
    assert (first[1].span_text(first[1].verb_span), first[1].relation, first[1].landmark) == (
        "walk straight",
        "through",
        "the door near the elevators",
    )


def test_spans_fall_inside_their_text(corpus: list[AnnotatedSDC]) -> None:
    for sdc in corpus:
        for start, end in (sdc.relation_span, sdc.landmark_span, sdc.figure_span, sdc.verb_span):
            assert 0 <= start <= end <= len(sdc.text)


def test_paragraphs_are_joined_with_newlines(corpus: list[AnnotatedSDC]) -> None:
    assert any("\n" in sdc.text for sdc in corpus)


def test_evaluation_scores(corpus: list[AnnotatedSDC]) -> None:
    scores = evaluate_parser(corpus)
    assert scores.sdcs == 2590
    assert 500 < scores.evaluated < scores.sdcs
    assert scores.with_landmark <= scores.evaluated
    assert scores.predicted > 0 and scores.relation_hits > 0
    for value in (
        scores.relation_precision,
        scores.relation_recall,
        scores.relation_f1,
        scores.landmark_precision,
        scores.landmark_recall,
        scores.landmark_f1,
    ):
        assert 0.0 <= value <= 1.0
    # Route directions are imperative; the parser refuses those, so recall stays low.
    assert scores.relation_recall < 0.2
    assert sum(count for _, count in scores.gold_relations) == scores.evaluated


def test_scores_are_formatted_one_fact_a_line(corpus: list[AnnotatedSDC]) -> None:
    lines = format_scores(evaluate_parser(corpus)).splitlines()
    assert lines[0] == "annotated SDCs: 2590"
    assert any(line.startswith("relation: precision ") for line in lines)
    assert any(line.startswith("landmark: precision ") for line in lines)


def test_main_eval_default_and_missing_folder(tmp_path: Path) -> None:
    code, text = main_eval(None)
    assert code == 0 and "annotated SDCs: 2590" in text
    with pytest.raises(CorpusError):
        main_eval(tmp_path / "absent")
    with pytest.raises(SemanticMapsError, match="no '\\* \\(Final\\).ods'"):
        main_eval(tmp_path)


def test_missing_annotation_file_is_an_error(tmp_path: Path) -> None:
    shutil.copy(default_corpus_dir() / FLOOR1, tmp_path / FLOOR1)
    with pytest.raises(CorpusError, match="missing annotation file"):
        read_corpus(tmp_path)


def test_lenient_reading_keeps_only_readable_segments() -> None:
    clauses = read_leniently("Walk down the hall, the kitchen is past the lab, and turn left.")
    assert [(c.figure, c.relation, c.landmark) for c in clauses] == [("kitchen", "past", "lab")]


@pytest.mark.parametrize(
    ("predicted", "annotated", "same"),
    [
        ("hallway", "the hall", True),
        ("walls", "the walls on the right", True),
        ("door near the elevators", "the door near the elevators", True),
        ("door", "the door near the elevators", False),
        ("kitchen", "the lab", False),
        ("", "", False),
    ],
)
def test_landmark_matching(predicted: str, annotated: str, same: bool) -> None:
    assert landmarks_match(predicted, annotated) is same

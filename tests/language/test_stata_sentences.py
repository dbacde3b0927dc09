"""The parser's sentence-level scores on the Stata corpus, lenient reading, landmark matching."""

from __future__ import annotations

import pytest

from core.language.stata_corpus import AnnotatedSDC, default_corpus_dir, read_corpus
from core.language.stata_sentences import evaluate_parser, landmarks_match, read_leniently


@pytest.fixture(scope="module")
def corpus() -> list[AnnotatedSDC]:
    return read_corpus(default_corpus_dir())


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
    # the shipped parser's numbers, as ``semantic-maps eval-parser`` prints them
    assert (scores.evaluated, scores.sentences, scores.sentences_with_clauses) == (608, 470, 13)
    assert (scores.predicted, scores.relation_hits, scores.landmark_hits) == (13, 13, 10)
    assert scores.gold_relations[:3] == (("through", 228), ("past", 173), ("down", 119))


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

"""The Stata route-direction corpus: reader counts and spans on the copied files, errors."""

from __future__ import annotations

import shutil
from collections import Counter
from pathlib import Path

import pytest

from core.errors import SemanticMapsError
from core.language.stata_corpus import AnnotatedSDC, CorpusError, default_corpus_dir, read_corpus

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


def test_missing_or_empty_corpus_folder_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(CorpusError, match="no such corpus folder"):
        read_corpus(tmp_path / "absent")
    with pytest.raises(SemanticMapsError, match="no '\\* \\(Final\\).ods'"):
        read_corpus(tmp_path)


def test_missing_annotation_file_is_an_error(tmp_path: Path) -> None:
    shutil.copy(default_corpus_dir() / FLOOR1, tmp_path / FLOOR1)
    with pytest.raises(CorpusError, match="missing annotation file"):
        read_corpus(tmp_path)

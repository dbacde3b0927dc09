"""Phrase-level parser scores on the shipped Stata corpus."""

from __future__ import annotations

import pytest

from core.language.stata_corpus import default_corpus_dir, read_corpus
from core.language.stata_phrases import PhraseScores, evaluate_phrases, spatial_phrase


def test_spatial_phrases_are_read_into_relation_and_landmark() -> None:
    sdcs = read_corpus(default_corpus_dir())
    scores = evaluate_phrases(sdcs)
    assert scores.evaluated > 500
    assert scores.relation_hits / scores.understood > 0.95  # what it reads, it reads right
    assert scores.relation_hits / scores.evaluated > 0.7
    assert scores.landmark_hits / scores.evaluated > 0.7


def test_phrase_runs_from_relation_to_landmark() -> None:
    sdc = next(
        s
        for s in read_corpus(default_corpus_dir())
        if s.relation.strip().lower() == "through" and s.landmark.strip()
    )
    phrase = spatial_phrase(sdc)
    assert phrase.lower().startswith("through") and phrase.endswith(sdc.landmark.strip())


def test_phrase_scores_ratios_and_empty_counts() -> None:
    scores = PhraseScores(evaluated=10, understood=8, relation_hits=6, landmark_hits=0)
    assert scores.precision(6) == 0.75 and scores.recall(6) == 0.6
    assert scores.f1(6) == pytest.approx(2 * 0.75 * 0.6 / 1.35)
    assert scores.f1(scores.landmark_hits) == 0.0
    assert PhraseScores(0, 0, 0, 0).precision(0) == 0.0 == PhraseScores(0, 0, 0, 0).recall(0)

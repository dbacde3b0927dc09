"""The held-out speech benchmark: what it speaks is not what its language model learnt."""

from __future__ import annotations

import re
from collections import Counter

import pytest

from core.language.lexicon import tokens
from core.speech.benchmark import held_out_set, recognizer_for, spoken_cases, vocabulary_of
from core.speech.language_model import domain_sentences
from core.speech.paraphrases import held_out_forms, paraphrase_set


@pytest.fixture(scope="module")
def cases() -> list:
    return spoken_cases(1000, (None,))


def _normal(text: str) -> str:
    return " ".join(tokens(text))


def test_the_held_out_half_spans_every_family_and_is_deterministic() -> None:
    spoken = held_out_set()
    assert [p.text for p in spoken] == [p.text for p in held_out_set()]
    families = Counter(p.family for p in spoken)
    everyone = Counter(p.family for p in paraphrase_set() if p.meaning)
    assert set(families) == set(everyone)
    assert all(everyone[f] / 3 <= families[f] <= 2 * everyone[f] / 3 for f in everyone)
    assert len(spoken) * 3 >= 150  # at least 150 spoken utterances over the conditions


def test_the_held_out_model_never_saw_a_spoken_sentence_or_its_form(cases: list) -> None:
    spoken = {_normal(c.paraphrase.text) for c in cases}
    assert len(spoken) == len(held_out_set())
    recognizer = recognizer_for("held-out", cases)
    trained = set(recognizer.model.sentences)
    assert trained and not spoken & trained
    arpa_text = recognizer.model.arpa
    assert "\\3-grams:" in arpa_text
    # nor a held-out template filled with any place (the forms themselves are unseen)
    forms = held_out_forms()
    assert not forms & set(trained)
    for place in vocabulary_of(cases):
        for form in forms:
            if "{y}" not in form and "{x_cut}" not in form:
                text = _normal(form.format(x=place, X=place.upper()))
                assert text not in trained, text


def test_the_in_domain_model_did_see_them_and_knows_the_same_places(cases: list) -> None:
    spoken = {_normal(c.paraphrase.text) for c in cases}
    held_out = domain_sentences(vocabulary_of(cases), held_out_forms() | spoken)
    in_domain = domain_sentences(vocabulary_of(cases))
    assert spoken & set(in_domain)  # the leak the held-out mode removes (some verbatim)
    places = vocabulary_of(cases)
    single = [f for f in held_out_forms() if "{x}" in f and "{y}" not in f and "{x_cut}" not in f]
    filled = [{_normal(f.format(x=p, X=p.upper())) for p in places} for f in single]
    patterns = [
        re.compile(" ".join("[a-z' ]+" if t == "x" else re.escape(t) for t in tokens(f)))
        for f in single
    ]
    assert all(any(p.fullmatch(s) for s in in_domain) for p in patterns)  # every form seen
    assert not any(sentences & set(held_out) for sentences in filled)
    words = {w for s in held_out for w in s.split()}
    assert all(word in words for place in vocabulary_of(cases) for word in place.split())


def test_an_unknown_mode_is_refused(cases: list) -> None:
    with pytest.raises(ValueError, match="unknown mode"):
        recognizer_for("typed", cases)

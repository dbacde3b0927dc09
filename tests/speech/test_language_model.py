"""The domain language model: the parser's forms about the session's places."""

from __future__ import annotations

import pocketsphinx

from core.language.parser import parse
from core.speech.language_model import build_model, domain_sentences


def test_sentences_carry_the_session_vocabulary_in_the_parsers_forms() -> None:
    sentences = domain_sentences(["Carrie's Office", "robot garage"])
    assert "this is the robot garage" in sentences
    assert any("carrie's office" in sentence for sentence in sentences)
    assert all(sentence == sentence.lower() and "," not in sentence for sentence in sentences)
    understood = sum(parse(sentence).understood for sentence in sentences)
    assert understood / len(sentences) > 0.9


def test_words_the_dictionary_lacks_are_left_out_and_reported() -> None:
    decoder = pocketsphinx.Decoder(loglevel="FATAL")
    model = build_model(["zorblax atrium"], lambda w: decoder.lookup_word(w) is not None)
    assert "zorblax" in model.unknown_words
    assert not any("zorblax" in sentence for sentence in model.sentences)
    assert model.arpa.startswith("\\data\\") or "\\data\\" in model.arpa[:200]
    assert "\\3-grams:" in model.arpa

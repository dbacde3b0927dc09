"""The recognizer's grammar: what it generates the parser understands, it holds the
session's places, and pocketsphinx decodes speech with it."""

from __future__ import annotations

import random

import pocketsphinx
import pytest

from core.language.parser import parse
from core.speech.grammar import Grammar, build_grammar
from core.speech.hypotheses import merged
from core.speech.recognizer import Recognizer
from core.speech.synthesis import speak
from core.speech.transcript import Alternative, best_understood
from tests.speech.conftest import needs_synthesis

SESSION = ["robotics lab", "loading dock", "Server Room", "xyzzy annex"]


@pytest.fixture(scope="module")
def dictionary() -> pocketsphinx.Decoder:
    return pocketsphinx.Decoder(loglevel="FATAL")


@pytest.fixture(scope="module")
def grammar(dictionary: pocketsphinx.Decoder) -> Grammar:
    return build_grammar(SESSION, lambda word: dictionary.lookup_word(word) is not None)


def test_every_sentence_it_generates_is_understood_by_the_parser(grammar: Grammar) -> None:
    rng = random.Random(7)
    sentences = {grammar.sample(rng) for _ in range(3000)}
    assert len(sentences) > 2500  # a wide grammar, not a handful of sentences
    refused = {text: parse(text).reason for text in sentences if not parse(text).understood}
    assert not refused


def test_it_holds_the_session_places_and_leaves_out_unpronounceable_words(
    grammar: Grammar,
) -> None:
    assert {"robotics lab", "loading dock", "server room"} <= set(grammar.places)
    assert "xyzzy annex" not in grammar.places and "xyzzy" in grammar.unknown_words
    assert {"lab", "corridor", "lecture hall"} <= set(grammar.places)  # the lexicon's
    text = grammar.jsgf()
    assert text.startswith("#JSGF V1.0;") and "public <utterance>" in text
    assert "robotics lab" in text and "xyzzy" not in text
    rng = random.Random(3)
    figures = {c.figure for _ in range(3000) for c in parse(grammar.sample(rng)).clauses}
    assert {"robotics lab", "loading dock", "server room"} <= figures


def test_it_is_built_from_the_parser_tables_it_reads(grammar: Grammar) -> None:
    relations = {" ".join(phrase) for phrase in grammar.rules["relation"]}
    assert {"next to", "across from", "at the far end of", "just past"} <= relations
    assert "further than" in relations  # read since a modifier may begin a relation
    presentatives = {" ".join(phrase) for phrase in grammar.rules["presentative"]}
    assert {"this is", "we are in", "here we are in", "over here is"} <= presentatives
    assert ("on", "your", "left") in grammar.rules["sided"]


@needs_synthesis
def test_pocketsphinx_decodes_speech_with_it(
    dictionary: pocketsphinx.Decoder, grammar: Grammar
) -> None:
    decoder = pocketsphinx.Decoder(loglevel="FATAL", beam=1e-40, wbeam=1e-24, maxhmmpf=3000)
    decoder.add_jsgf_string("guide", grammar.jsgf())
    decoder.activate_search("guide")
    decoder.start_utt()
    decoder.process_raw(speak("the robotics lab is next to the loading dock", "en-us", 150))
    decoder.end_utt()
    heard = parse(decoder.hyp().hypstr)
    assert heard.understood
    assert [(c.figure, c.relation, c.landmark) for c in heard.clauses] == [
        ("robotics lab", "next to", "loading dock")
    ]


def test_merged_n_best_keeps_the_leader_first_and_the_mass_at_most_one() -> None:
    leader = (Alternative("this is the lab", 0.8), Alternative("this is a lab", 0.2))
    other = (Alternative("this is the lab", 0.6), Alternative("the lab", 0.4))
    out = merged(leader, other)
    assert [a.text for a in out] == ["this is the lab", "this is a lab", "the lab"]
    assert out[0].confidence == 0.8 == max(a.confidence for a in out)
    assert sum(a.confidence for a in out) == pytest.approx(1.0)
    assert merged((), other) == other
    assert merged(leader, leader[:1]) == leader


@needs_synthesis
def test_the_recognizer_with_the_grammar_merges_both_n_bests() -> None:
    recognizer = Recognizer(["robotics lab", "loading dock"], nbest=4, grammar=True)
    assert recognizer.grammar is not None
    text = "the robotics lab is next to the loading dock"
    transcript = recognizer.transcribe(speak(text, "en-us", 150))
    confidences = [a.confidence for a in transcript.alternatives]
    assert confidences[0] == max(confidences) and sum(confidences) <= 1.0 + 1e-9
    assert len({a.text for a in transcript.alternatives}) == len(transcript.alternatives)
    choice = best_understood(transcript.alternatives)
    assert choice is not None and choice.alternative.text == text
    assert Recognizer(nbest=2).grammar is None  # off unless asked (USE_GRAMMAR)

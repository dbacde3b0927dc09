"""The domain language model: the parser's forms about the session's places."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pocketsphinx

from core.language.parser import parse
from core.speech.language_model import build_model, compounded, domain_sentences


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


def test_several_word_places_are_single_words_of_the_model() -> None:
    decoder = pocketsphinx.Decoder(loglevel="FATAL")
    model = build_model(["robot garage"], lambda w: decoder.lookup_word(w) is not None)
    assert "robot_garage" in model.compounds and "robotics_lab" in model.compounds
    assert "this is the robot_garage" in model.sentences
    assert not any(" garage" in sentence for sentence in model.sentences)
    separate = build_model(
        ["robot garage"], lambda w: decoder.lookup_word(w) is not None, (), False
    )
    assert not separate.compounds and "this is the robot garage" in separate.sentences


def test_compounded_joins_the_longest_place_first() -> None:
    names = ["elevator lobby", "elevator lobby area", "lobby"]
    assert compounded("the elevator lobby area is here", names) == "the elevator_lobby_area is here"
    assert compounded("past the elevator lobby", names) == "past the elevator_lobby"


def test_the_same_labels_give_the_same_model_in_any_process() -> None:
    """A set's order changes with string hashing from one process to the next; the model
    built from a session's labels does not (they are sorted)."""
    code = (
        "import hashlib; from core.speech.recognizer import Recognizer; r = Recognizer(['gym']);"
        " r.set_vocabulary(['gym', 'elevator lobby', 'tea kitchen', 'robot garage', 'mail room']);"
        " print(hashlib.sha256(r.model.arpa.encode()).hexdigest())"
    )
    root = str(Path(__file__).resolve().parents[2])
    digests = {
        subprocess.run(
            [sys.executable, "-c", code],
            env=os.environ | {"PYTHONHASHSEED": str(seed), "PYTHONPATH": root},
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        for seed in (0, 1, 2, 3)
    }
    assert len(digests) == 1 and len(digests.pop()) == 65

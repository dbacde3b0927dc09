"""The domain decoder's dictionary: only the model's words, heard as with the whole one."""

from __future__ import annotations

import tempfile
import threading
from pathlib import Path

import pocketsphinx

from core.speech import recognizer as recognition
from core.speech.dictionary import DomainWords, entries, known, lines, phones, rank, word_of
from core.speech.language_model import DomainModel, build_model
from core.speech.recognizer import FALLBACK_BEAMS, NBEST, Recognizer
from core.speech.synthesis import speak
from tests.speech.conftest import needs_synthesis

PLACES = ["copy room", "loading dock", "robot garage"]


def test_every_entry_is_found_as_the_whole_dictionary_has_it() -> None:
    """The file is sorted by word with each word's alternates right after it (what the
    bisection needs), and every entry found is the one pocketsphinx loaded."""
    full = pocketsphinx.Decoder(loglevel="FATAL", lm=None)
    listed = lines()
    assert len(listed) > 130_000
    words = [word_of(line) for line in listed]
    assert words == sorted(words)
    count = 0
    for word in dict.fromkeys(words):
        found = entries(word)
        assert found[0][0] == word and rank(word) == count
        for name, pronounced in found:
            assert full.lookup_word(name) == pronounced
        count += len(found)
    assert count == len(listed)
    assert [name for name, _ in entries("robot")] == ["robot", "robot(2)"]
    assert known("garage") and not known("zorblax") and not known("robot(2)")
    assert not known("") and not known("zzzzzzzz") and entries("aaaa") == ()
    assert phones("robot_garage") == "R OW B AA T G ER AA ZH"
    assert phones("robot_zorblax") is None


def test_the_domain_decoder_holds_what_its_model_says_and_grows_with_it() -> None:
    recognizer = Recognizer(["copy room"])
    decoder = recognizer.decoder
    said = {word for sentence in recognizer.model.sentences for word in sentence.split()}
    assert decoder.lookup_word("robot(2)") == "R OW B AH T"  # "robotics lab" is a lexicon type
    assert decoder.lookup_word("copy_room") == "K AA P IY R UW M"
    assert decoder.lookup_word("garage") is None and decoder.lookup_word("zebra") is None
    assert recognizer._words.words == {word for word in said if known(word)}
    assert decoder.lookup_word("aquarium") is None
    assert recognizer.set_vocabulary(["garage sale", "aquarium"])
    assert decoder.lookup_word("aquarium") == entries("aquarium")[0][1]
    assert decoder.lookup_word("garage") is None  # said only in the compound
    assert decoder.lookup_word("garage_sale") == "G ER AA ZH S EY L"
    assert decoder.lookup_word("copy_room") == "K AA P IY R UW M"  # the compounds kept


@needs_synthesis
def test_the_general_decoder_is_loaded_at_the_first_fallback() -> None:
    recognizer = Recognizer(["copy room"])
    heard = recognizer.transcribe(speak("this is the copy room", "en-us", 150))
    assert heard.best is not None and heard.best.text == "this is the copy room"
    assert recognizer._general is None  # understood: no fallback, no general model loaded
    heard = recognizer.transcribe(speak("purple monkey dishwasher", "en-us", 150))
    assert any(a.model == "general" for a in heard.alternatives)
    general = recognizer._general
    assert general is not None and recognizer.general is general


@needs_synthesis
def test_the_n_best_equals_a_whole_dictionary_decoders() -> None:
    """The same search: the domain model in a decoder that loaded the whole dictionary
    (its compounds added after it, as before) hears each clip as the recognizer does,
    alternatives and confidences equal, after a rebuild too. Both decode the same clips in
    turn (a decoder's live CMN carries over); the dither's generator is sphinxbase's one
    per process, reseeded whenever a decoder is made: so it is, before each decode."""
    recognizer, whole = Recognizer(PLACES[:2]), _WholeDictionary()
    clips = [
        speak(text, voice, 160)
        for text, voice in [
            ("this is the copy room", "en-us"),
            ("the loading dock is past the robot garage", "en-us+f3"),
            ("purple monkey dishwasher", "en-us"),  # the general model's fallback
        ]
    ]
    for vocabulary in (PLACES[:2], PLACES):
        recognizer.set_vocabulary(vocabulary)
        whole.hold(recognizer.model)
        for pcm in clips:
            recognition._domain_decoder()
            heard = recognizer.transcribe(pcm)
            recognition._domain_decoder()
            assert heard == whole.transcribe(pcm)
            assert heard.best is not None and len(heard.alternatives) > 2
        assert heard.alternatives[-1].model == "general"


class _WholeDictionary(Recognizer):
    """A recognizer whose domain decoder holds the whole dictionary, given its models."""

    def __init__(self) -> None:
        self.nbest, self.lock, self.grammar = NBEST, threading.Lock(), None
        self._fallback_beams, self._general = FALLBACK_BEAMS, None
        self.decoder = recognition._decoder(fwdflat=False)

    def hold(self, model: DomainModel) -> None:
        new = [word for word in model.compounds if self.decoder.lookup_word(word) is None]
        for index, word in enumerate(new):  # as the recognizer did, the last one updating
            self.decoder.add_word(word, phones(word) or "", update=index == len(new) - 1)
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "domain.arpa"
            path.write_text(model.arpa)
            lm = pocketsphinx.NGramModel(self.decoder.config, self.decoder.logmath, str(path))
        self.decoder.add_lm(recognition.DOMAIN, lm)


def test_words_are_added_once() -> None:
    words = DomainWords(recognition._domain_decoder())
    model = build_model(["copy room"], known)
    said = {word for sentence in model.sentences for word in sentence.split()}
    words.hold(said)
    held = (set(words.words), list(words.compounds))
    assert held[0] == {word for word in said if known(word)} and "copy_room" in held[1]
    words.hold(said | {"garage"})
    assert words.words == held[0] | {"garage"} and words.compounds == held[1]
    assert words.decoder.lookup_word("copy_room") == "K AA P IY R UW M"

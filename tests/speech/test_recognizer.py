"""Recognition of clips spoken by espeak-ng: n-best, confidences, the choice, streaming."""

from __future__ import annotations

import pytest

from core.speech.audio import AudioError
from core.speech.recognizer import Recognizer
from core.speech.synthesis import speak, with_noise
from core.speech.transcript import best_understood
from tests.speech.conftest import needs_synthesis

pytestmark = needs_synthesis

# sentences and voices the shipped recognizer gets right (the benchmark measures the rest)
CLEAR = [
    # heard as "we'll come everyone ..." since whole clips are normalized over all of
    # themselves (Recognizer.transcribe: full_utt), which the spoken sample tour needed
    pytest.param(
        "welcome everyone to the loading dock",
        "en-us+f3",
        180,
        "loading dock",
        marks=pytest.mark.xfail(reason="'welcome' heard as \"we'll come\"", strict=True),
    ),
    ("you can see the server room on the right", "en-us", 160, "server room"),
    ("this is the copy room", "en-us", 150, "copy room"),
]


@pytest.mark.parametrize(("text", "voice", "wpm", "figure"), CLEAR)
def test_clear_speech_is_heard_and_understood(
    recognizer: Recognizer, text: str, voice: str, wpm: int, figure: str
) -> None:
    transcript = recognizer.transcribe(speak(text, voice, wpm))
    assert transcript.duration_s > 1.0
    domain = [a.confidence for a in transcript.alternatives if a.model == "domain"]
    assert 1 <= len(domain) <= recognizer.nbest
    assert all(0.0 <= c <= 1.0 for c in domain) and sum(domain) <= 1.0 + 1e-9
    assert domain[0] == max(domain) > 0.5
    assert len({a.text for a in transcript.alternatives}) == len(transcript.alternatives)
    assert not any("_" in a.text for a in transcript.alternatives)  # places split into words
    choice = best_understood(transcript.alternatives)
    assert choice is not None and choice.result.understood
    assert choice.result.clauses[0].figure == figure
    assert transcript.alternatives[0].model == "domain"


def test_streamed_chunks_give_the_same_words_as_one_clip(recognizer: Recognizer) -> None:
    pcm = speak("this is the copy room", "en-us", 150)
    whole = recognizer.transcribe(pcm)
    with recognizer.stream() as stream:
        for start in range(0, len(pcm), 3200):
            stream.feed(pcm[start : start + 3200])
        assert stream.duration_s == pytest.approx(whole.duration_s)
        streamed = stream.finish()
    assert streamed.best is not None and whole.best is not None
    assert streamed.best.text == whole.best.text


def test_out_of_grammar_speech_falls_back_to_the_general_model(recognizer: Recognizer) -> None:
    transcript = recognizer.transcribe(speak("purple monkey dishwasher", "en-us", 150))
    first = best_understood(transcript.alternatives[:1])
    assert first is not None and not first.result.understood
    general = [a for a in transcript.alternatives if a.model == "general"]
    assert general and len(transcript.alternatives) <= 2 * recognizer.nbest


def test_silence_and_noise_give_no_confident_words(recognizer: Recognizer) -> None:
    silence = bytes(32_000)
    transcript = recognizer.transcribe(silence)
    assert transcript.best is None or transcript.best.confidence < 0.9
    noisy = with_noise(speak("this is the copy room", "en-us", 160), snr_db=-20.0, seed=1)
    choice = best_understood(recognizer.transcribe(noisy).alternatives)
    assert choice is None or choice.alternative.text != "this is the copy room"


def test_a_chunk_that_splits_a_sample_is_refused(recognizer: Recognizer) -> None:
    with recognizer.stream() as stream, pytest.raises(AudioError, match="whole number"):
        stream.feed(b"\x00\x01\x02")


def test_new_labels_rebuild_the_model(recognizer: Recognizer) -> None:
    assert not recognizer.set_vocabulary(["copy room"])
    fresh = Recognizer()
    assert "robot_garage" not in " ".join(fresh.model.sentences)
    assert fresh.set_vocabulary(["robot garage"])
    assert "this is the robot_garage" in fresh.model.sentences
    assert fresh.decoder.lookup_word("robot_garage") == "R OW B AA T G ER AA ZH"

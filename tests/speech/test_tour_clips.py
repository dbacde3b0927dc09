"""Speech in tours: utterances naming audio clips (version 2), transcribed when read, and
the spoken sample tour replayed through the engine."""

from __future__ import annotations

import gzip
from pathlib import Path

import pytest

from core.config import EngineConfig
from core.errors import TourFormatError
from core.evaluation.replay import ReplayResult, replay
from core.speech.audio import write_wav
from core.speech.synthesis import speak
from core.tours.format import TourHeader, UtteranceMessage
from core.tours.io import TourReader, write_tour
from core.tours.samples import resolve_tour
from tests.speech.conftest import needs_synthesis

SPOKEN = "stata_floor1_spoken"


def _header(version: int) -> TourHeader:
    with TourReader(resolve_tour(SPOKEN), transcribe=False) as reader:
        return reader.header.model_copy(update={"version": version})


def test_a_clip_is_speech_and_left_out_when_absent() -> None:
    with pytest.raises(ValueError, match="need source 'speech'"):
        UtteranceMessage(t=0.0, text="this is the gym", audio="a.wav")
    typed = UtteranceMessage(t=0.0, text="this is the gym")
    assert "audio" not in typed.model_dump_json()


def test_a_version_1_tour_may_not_name_a_clip(tmp_path: Path) -> None:
    said = UtteranceMessage(t=0.0, text="this is the gym", source="speech", audio="a.wav")
    path = tmp_path / "old.jsonl"
    write_tour(path, _header(1), [said])
    with TourReader(path) as reader, pytest.raises(TourFormatError, match="needs version 2"):
        list(reader)


@pytest.mark.parametrize("clip", ["../outside.wav", "/etc/outside.wav", "a/../../outside.wav"])
def test_a_clip_outside_the_tours_folder_is_refused(tmp_path: Path, clip: str) -> None:
    (tmp_path / "outside.wav").write_bytes(b"")  # an upload may not read the server's files
    folder = tmp_path / "tour"
    folder.mkdir()
    said = UtteranceMessage(t=0.0, text="this is the gym", source="speech", audio=clip)
    write_tour(folder / "tour.jsonl", _header(2), [said])
    with (
        TourReader(folder / "tour.jsonl") as reader,
        pytest.raises(TourFormatError, match="must lie in the tour's folder"),
    ):
        list(reader)


@needs_synthesis
def test_a_clip_is_read_as_its_n_best(tmp_path: Path) -> None:
    write_wav(tmp_path / "clip.wav", speak("this is the copy room", "en-us", 150))
    written = UtteranceMessage(t=1.0, text="the script", source="speech", audio="clip.wav")
    write_tour(tmp_path / "tour.jsonl", _header(2), [written])
    with TourReader(tmp_path / "tour.jsonl") as reader:
        (heard,) = list(reader)
    assert isinstance(heard, UtteranceMessage)
    assert heard.text == "this is the copy room" and heard.audio is None
    assert heard.chosen is not None and heard.alternatives[heard.chosen].text == heard.text
    assert heard.confidence == heard.alternatives[heard.chosen].confidence
    (tmp_path / "clip.wav").unlink()
    with (
        TourReader(tmp_path / "tour.jsonl") as reader,
        pytest.raises(TourFormatError, match="clip"),
    ):
        list(reader)


def test_the_spoken_tour_reads_back_byte_for_byte_untranscribed(tmp_path: Path) -> None:
    path = resolve_tour(SPOKEN)
    with TourReader(path, transcribe=False) as reader:
        header, messages = reader.header, list(reader)
    clips = [m.audio for m in messages if isinstance(m, UtteranceMessage)]
    assert header.version == 2 and len(clips) == 5
    assert all(clip and (path.parent / clip).is_file() for clip in clips)
    write_tour(tmp_path / "again.jsonl.gz", header, messages)
    assert gzip.decompress((tmp_path / "again.jsonl.gz").read_bytes()) == gzip.decompress(
        path.read_bytes()
    )


@pytest.fixture(scope="module")
def replayed() -> ReplayResult:
    return replay(resolve_tour(SPOKEN), EngineConfig(particles=3), name=SPOKEN)


def test_replaying_the_spoken_tour_labels_its_places(replayed: ReplayResult) -> None:
    assert {"hallway", "gym"} <= set(replayed.snapshot.vocabulary)
    assert replayed.metrics["semantic_accuracy"]["gym"] > 0.5


# The first clip ("okay everybody this is the elevator lobby") is heard as "... the later
# lobby"; the label then joins the language model and the last clip is heard the same way.
@pytest.mark.xfail(reason="'elevator lobby' misheard as 'later lobby' (then learned)", strict=True)
def test_replaying_the_spoken_tour_labels_the_elevator_lobby(replayed: ReplayResult) -> None:
    assert "elevator lobby" in replayed.snapshot.vocabulary

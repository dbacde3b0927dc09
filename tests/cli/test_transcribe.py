"""``semantic-maps transcribe``: the n-best and the parse of a clip, as text or JSON."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli.main import main
from app.cli.transcribe import format_speech_scores, format_transcript
from core.speech.audio import write_wav
from core.speech.benchmark import ConditionScores
from core.speech.synthesis import available, speak
from core.speech.transcript import Alternative, Transcript, best_understood

needs_synthesis = pytest.mark.skipif(available() is not None, reason=f"{available()}")


@pytest.fixture(scope="module")
def clip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if available() is not None:
        pytest.skip(f"speech synthesis: {available()}")
    path = tmp_path_factory.mktemp("clips") / "welcome.wav"
    # en-us+f3 at 180 wpm is heard "we'll come ..." since clips are normalized whole: a
    # recognition miss kept as a strict xfail in tests/speech/test_recognizer.py; this file
    # tests the command's output, so it speaks the sentence in the voice heard best
    write_wav(path, speak("welcome everyone to the loading dock", "en-us", 160))
    return path


@needs_synthesis
def test_transcribe_prints_the_nbest_and_the_parse(
    clip: Path, capsys: pytest.CaptureFixture
) -> None:
    assert main(["transcribe", str(clip)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith(" s:") and "alternative(s)" in lines[0]
    assert (
        lines[1].startswith(" * ") and "[domain] welcome everyone to the loading dock" in lines[1]
    )
    assert "understood: 1 clause(s)" in lines
    assert "  egocentric: here is loading dock (type loading dock)" in lines


@needs_synthesis
def test_transcribe_json(clip: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["transcribe", "--json", str(clip), "--vocabulary", "loading dock"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["alternatives"][0]["text"] == "welcome everyone to the loading dock"
    assert 0.5 < payload["alternatives"][0]["confidence"] <= 1.0
    assert payload["choice"]["index"] == 0
    assert payload["choice"]["parse"]["clauses"][0]["figure"] == "loading dock"
    assert payload["duration_s"] > 1.0


def test_a_file_that_is_not_audio_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    (tmp_path / "notes.wav").write_text("hello")
    assert main(["transcribe", str(tmp_path / "notes.wav")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("semantic-maps: error: ") and "not a PCM WAV file" in err
    assert len(err.strip().splitlines()) == 1


def test_format_transcript_marks_the_choice() -> None:
    transcript = Transcript(
        (Alternative("is this the lab", 0.6), Alternative("this is the lab", 0.3, "general")),
        1.5,
    )
    text = format_transcript(transcript, best_understood(transcript.alternatives))
    assert text.splitlines()[:3] == [
        "2 alternative(s), 1.50 s:",
        "   0.60 [domain] is this the lab",
        " * 0.30 [general] this is the lab",
    ]
    assert format_transcript(Transcript((), 0.5), None) == "heard nothing in 0.50 s of audio"


def test_format_speech_scores_one_line_per_condition() -> None:
    scores = [ConditionScores("clean", 160, 0.25, 0.5, 1.0, 0.2, 0.9)]
    lines = format_speech_scores(scores).splitlines()
    assert (
        lines[0].split()
        == ["condition", "n", "WER", "spoken", "typed", "ratio", "p50", "s"][:3]
        + lines[0].split()[3:]
    )
    assert lines[1].split() == ["clean", "160", "0.250", "0.500", "1.000", "0.500", "0.20", "0.90"]


@needs_synthesis
def test_bench_speech_runs_both_modes_on_a_tiny_count(capsys: pytest.CaptureFixture) -> None:
    assert main(["bench-speech", "--count", "2", "--clean-only", "--lm", "both"]) == 0
    blocks = capsys.readouterr().out.strip().split("\n\n")
    assert [block.splitlines()[0].split(" (")[0] for block in blocks] == [
        "language model: held-out",
        "language model: in-domain",
    ]
    for block in blocks:
        header, row = block.splitlines()[1:]
        assert header.split()[:3] == ["condition", "n", "WER"]
        assert row.split()[:2] == ["clean", "2"]
        assert row.split()[4] == "1.000"  # the typed text parses as meant

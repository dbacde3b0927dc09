"""Clips to 16 kHz mono 16-bit PCM: conversions, and clear refusals."""

from __future__ import annotations

import wave
from pathlib import Path

import numpy as np
import pytest

from core.speech.audio import (
    AudioError,
    check_pcm,
    duration_s,
    read_wav,
    resample,
    samples_of,
    write_wav,
)


def _write(path: Path, samples: np.ndarray, rate: int, channels: int, width: int = 2) -> None:
    with wave.open(str(path), "wb") as clip:
        clip.setnchannels(channels)
        clip.setsampwidth(width)
        clip.setframerate(rate)
        clip.writeframes(samples.astype("<i2" if width == 2 else "u1").tobytes())


def test_round_trip_at_16_khz(tmp_path: Path) -> None:
    tone = (8000 * np.sin(np.arange(16_000) * 2 * np.pi * 440 / 16_000)).astype("<i2")
    write_wav(tmp_path / "tone.wav", tone.tobytes())
    pcm = read_wav(tmp_path / "tone.wav")
    assert pcm == tone.tobytes()
    assert duration_s(pcm) == pytest.approx(1.0)


def test_stereo_44k_is_averaged_and_resampled(tmp_path: Path) -> None:
    n = 44_100
    left = 6000 * np.sin(np.arange(n) * 2 * np.pi * 300 / 44_100)
    stereo = np.stack([left, left * 0.5], axis=1).reshape(-1)
    _write(tmp_path / "stereo.wav", stereo, 44_100, 2)
    samples = samples_of(read_wav(tmp_path / "stereo.wav"))
    assert samples.size == 16_000
    # the 300 Hz tone survives at 0.75 of the left amplitude (the two channels averaged)
    assert np.max(np.abs(samples)) == pytest.approx(0.75 * 6000, rel=0.02)
    spectrum = np.abs(np.fft.rfft(samples))
    assert np.argmax(spectrum) == pytest.approx(300, abs=2)


def test_eight_bit_and_non_wav_are_refused(tmp_path: Path) -> None:
    _write(tmp_path / "byte.wav", np.full(800, 128), 8000, 1, width=1)
    with pytest.raises(AudioError, match="8-bit samples, expected 16-bit PCM"):
        read_wav(tmp_path / "byte.wav")
    (tmp_path / "text.wav").write_text("not audio")
    with pytest.raises(AudioError, match="not a PCM WAV file"):
        read_wav(tmp_path / "text.wav")
    with pytest.raises(AudioError, match="no such file"):
        read_wav(tmp_path / "missing.wav")


def test_pcm_chunks_must_hold_whole_samples() -> None:
    check_pcm(b"\x00\x01")
    with pytest.raises(AudioError, match="3 bytes"):
        check_pcm(b"\x00\x01\x02")


def test_resample_keeps_duration() -> None:
    assert resample(np.zeros(8000), 8000).size == 16_000
    with pytest.raises(AudioError, match="not positive"):
        resample(np.zeros(10), 0)

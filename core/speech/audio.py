"""Clips as the recognizer wants them: 16 kHz mono 16-bit little-endian PCM.

A WAV file of another rate or with two channels is converted (channels averaged, rate
resampled linearly: speech needs nothing better); anything but 16-bit PCM is refused with
an ``AudioError`` that says what the file is. Raw PCM from the guide page (websocket binary
frames) is checked for a whole number of samples.
"""

from __future__ import annotations

import wave
from pathlib import Path

import numpy as np

from core.errors import SemanticMapsError

SAMPLE_RATE = 16_000
SAMPLE_BYTES = 2
NOISE_FLOOR = 100.0  # int16 units (about -50 dBFS): a microphone's hiss, see with_floor


class AudioError(SemanticMapsError):
    """A clip that cannot be read as speech: not a WAV file, not 16-bit PCM, empty."""


def read_wav(path: str | Path) -> bytes:
    """The clip at ``path`` as 16 kHz mono 16-bit PCM bytes."""
    try:
        with wave.open(str(path), "rb") as clip:
            channels, width, rate = clip.getnchannels(), clip.getsampwidth(), clip.getframerate()
            frames = clip.readframes(clip.getnframes())
    except FileNotFoundError as error:
        raise AudioError(f"{path}: no such file") from error
    except (wave.Error, EOFError) as error:
        raise AudioError(f"{path}: not a PCM WAV file ({error})") from error
    if width != SAMPLE_BYTES:
        raise AudioError(f"{path}: {8 * width}-bit samples, expected 16-bit PCM")
    samples = np.frombuffer(frames, dtype="<i2").reshape(-1, channels).mean(axis=1)
    return to_pcm(resample(samples, rate))


def write_wav(path: str | Path, pcm: bytes) -> None:
    """Write 16 kHz mono 16-bit PCM as a WAV file."""
    with wave.open(str(path), "wb") as clip:
        clip.setnchannels(1)
        clip.setsampwidth(SAMPLE_BYTES)
        clip.setframerate(SAMPLE_RATE)
        clip.writeframes(pcm)


def resample(samples: np.ndarray, rate: int) -> np.ndarray:
    """``samples`` (n,) at ``rate`` Hz resampled to ``SAMPLE_RATE`` (linear interpolation)."""
    if rate <= 0:
        raise AudioError(f"sample rate {rate} Hz is not positive")
    if rate == SAMPLE_RATE or samples.size == 0:
        return samples.astype(np.float64)
    count = int(round(samples.size * SAMPLE_RATE / rate))
    times = np.arange(count) * (rate / SAMPLE_RATE)
    return np.interp(times, np.arange(samples.size), samples.astype(np.float64))


def to_pcm(samples: np.ndarray) -> bytes:
    """Float samples (n,) in int16 units, clipped, as little-endian 16-bit PCM bytes."""
    return np.clip(np.round(samples), -32768, 32767).astype("<i2").tobytes()


def samples_of(pcm: bytes) -> np.ndarray:
    """16-bit PCM bytes as float samples (n,) in int16 units."""
    check_pcm(pcm)
    return np.frombuffer(pcm, dtype="<i2").astype(np.float64)


def check_pcm(pcm: bytes) -> None:
    """Raise ``AudioError`` unless ``pcm`` holds a whole number of 16-bit samples."""
    if len(pcm) % SAMPLE_BYTES:
        raise AudioError(f"{len(pcm)} bytes is not a whole number of 16-bit samples")


def with_floor(pcm: bytes, rng: np.random.Generator, std: float = NOISE_FLOOR) -> bytes:
    """``pcm`` with Gaussian noise of ``std`` added: synthesized or gated audio has stretches
    of digital silence, which the acoustic model never heard (on the speech benchmark's clean
    clips a floor of 100 cut the word error rate from 0.25 to 0.10); real microphones have
    this much hiss anyway."""
    samples = samples_of(pcm)
    return to_pcm(samples + rng.normal(0.0, std, samples.size))


def duration_s(pcm: bytes) -> float:
    """Seconds of 16 kHz mono 16-bit PCM."""
    return len(pcm) / (SAMPLE_BYTES * SAMPLE_RATE)

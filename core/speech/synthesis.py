"""Speech made on this machine: espeak-ng speaks, sox adds noise. For tests, the speech
benchmark and the sample tour's narration; nothing here runs in a session.

``speak`` returns 16 kHz mono 16-bit PCM with a little silence either side (push-to-talk
catches some); ``with_noise`` mixes pink noise from sox at a signal-to-noise ratio in dB
(powers over the whole clip), reproducibly for a seed. Both raise ``SynthesisError`` when
the tools are missing, with the package to install.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from core.errors import SemanticMapsError
from core.speech.audio import SAMPLE_RATE, read_wav, samples_of, to_pcm

VOICES = ("en-us", "en-gb", "en-us+f3", "en-gb-x-rp", "en-us+m3")
PAD_S = 0.25


class SynthesisError(SemanticMapsError):
    """espeak-ng or sox is missing or failed."""


def available() -> str | None:
    """None when espeak-ng and sox are both on PATH, else what is missing."""
    missing = [tool for tool in ("espeak-ng", "sox") if shutil.which(tool) is None]
    if not missing:
        return None
    return f"{' and '.join(missing)} not installed (apt-get install espeak-ng sox)"


def speak(text: str, voice: str = "en-us", words_per_minute: int = 160) -> bytes:
    """``text`` spoken by espeak-ng's ``voice`` as 16 kHz mono PCM, padded with silence."""
    _require()
    with tempfile.TemporaryDirectory() as folder:
        raw, clip = Path(folder) / "raw.wav", Path(folder) / "clip.wav"
        _run(["espeak-ng", "-v", voice, "-s", str(words_per_minute), "-w", str(raw), text])
        _run(
            ["sox", "-D", str(raw), "-r", str(SAMPLE_RATE), "-c", "1", "-b", "16", str(clip)]
            + ["pad", str(PAD_S), str(PAD_S)]
        )
        return read_wav(clip)


def with_noise(pcm: bytes, snr_db: float, seed: int = 0) -> bytes:
    """``pcm`` with sox's pink noise mixed in at ``snr_db`` (clip power over noise power)."""
    _require()
    speech = samples_of(pcm)
    seconds = max(speech.size / SAMPLE_RATE, 0.1)
    with tempfile.TemporaryDirectory() as folder:
        noise_path = Path(folder) / "noise.wav"
        _run(
            ["sox", "-R", "-n", "-r", str(SAMPLE_RATE), "-c", "1", "-b", "16", str(noise_path)]
            + ["synth", f"{seconds + 1:.3f}", "pinknoise", "vol", "0.5"]
        )
        noise = samples_of(read_wav(noise_path))
    noise = np.resize(np.roll(noise, seed * 997), speech.size)  # a seed picks the stretch
    power_speech = float(np.mean(speech**2)) or 1.0
    power_noise = float(np.mean(noise**2)) or 1.0
    scale = np.sqrt(power_speech / (power_noise * 10 ** (snr_db / 10)))
    return to_pcm(speech + scale * noise)


def _require() -> None:
    missing = available()
    if missing:
        raise SynthesisError(missing)


def _run(command: list[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SynthesisError(f"{command[0]} failed: {done.stderr.strip()[:200]}")

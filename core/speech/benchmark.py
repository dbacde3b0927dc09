"""The speech benchmark: paraphrases spoken by espeak-ng in several voices and speeds,
clean and with pink noise at 20 and 10 dB SNR, decoded as the guide page streams them.

Per condition (clean, 20 dB, 10 dB): word error rate of the decoder's first hypothesis;
parse accuracy from speech (the alternative the engine would choose,
``transcript.best_understood``, parses to exactly the intended clauses) next to the
accuracy of the same text typed; and latency from the end of speech to the parsed clauses.
Audio is fed in ``CHUNK_S`` chunks as it would arrive; latency is what decoding had not
caught up with when speech ended, plus closing the search, the fallback when needed and
parsing. The recognizer knows the places of the set (a session knows the labels heard).

The sentences spoken are the held-out half of the paraphrase set
(``paraphrases.held_out_forms``: every other form of each family, both its fillings, and
every other written sentence). Mode "held-out" builds the domain model without them, as a
guide's unseen phrasing meets it; "in-domain" builds it with them (every form, as the live
recognizer does), which overstates what unseen phrasing gets. Both modes decode the same
audio, one case after the other.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from core.language.lexicon import tokens
from core.language.parser import parse
from core.speech.audio import duration_s
from core.speech.paraphrases import Meaning, Paraphrase, held_out_forms, paraphrase_set
from core.speech.recognizer import Recognizer
from core.speech.synthesis import VOICES, speak, with_noise
from core.speech.transcript import best_understood

CHUNK_S = 0.1
SPEEDS_WPM = (140, 160, 180)
NOISE_DB: tuple[float | None, ...] = (None, 20.0, 10.0)
MODES = ("held-out", "in-domain")


@dataclass(frozen=True)
class SpokenCase:
    """One paraphrase as spoken: voice, speed, noise (None: clean)."""

    paraphrase: Paraphrase
    voice: str
    words_per_minute: int
    snr_db: float | None


@dataclass(frozen=True)
class CaseResult:
    """What became of one spoken case."""

    case: SpokenCase
    heard: str
    chosen: str
    word_errors: int
    words: int
    spoken_correct: bool
    typed_correct: bool
    latency_s: float
    audio_s: float


@dataclass(frozen=True)
class ConditionScores:
    """The scores of one noise condition."""

    condition: str
    utterances: int
    word_error_rate: float
    spoken_accuracy: float
    typed_accuracy: float
    latency_p50_s: float
    latency_p95_s: float

    @property
    def spoken_over_typed(self) -> float:
        """Parse accuracy from speech as a fraction of typed (the target is >= 0.9)."""
        return self.spoken_accuracy / self.typed_accuracy if self.typed_accuracy else 0.0


def held_out_set() -> list[Paraphrase]:
    """The meaningful paraphrases of the held-out forms: the sentences the bench speaks."""
    forms = held_out_forms()
    return [p for p in paraphrase_set() if p.meaning and p.form in forms]


def recognizer_for(mode: str, cases: Sequence[SpokenCase]) -> Recognizer:
    """The recognizer of a mode ("held-out" or "in-domain") knowing the cases' places."""
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}: one of {', '.join(MODES)}")
    if mode == "in-domain":
        return Recognizer(vocabulary_of(cases))
    spoken = {c.paraphrase.text for c in cases}
    return Recognizer(vocabulary_of(cases), held_out=held_out_forms() | spoken)


def spoken_cases(count: int, noise: Sequence[float | None] = NOISE_DB) -> list[SpokenCase]:
    """``count`` (at most all) held-out paraphrases, spread over the set, each in every noise
    condition; voices and speeds rotate."""
    meant = held_out_set()
    step = max(len(meant) / max(count, 1), 1.0)
    chosen = [meant[int(i * step)] for i in range(min(count, len(meant)))]
    return [
        SpokenCase(p, VOICES[i % len(VOICES)], SPEEDS_WPM[i % len(SPEEDS_WPM)], snr)
        for snr in noise
        for i, p in enumerate(chosen)
    ]


def vocabulary_of(cases: Sequence[SpokenCase]) -> list[str]:
    """The labels the cases mean: what a session would have heard."""
    labels = {m.figure for c in cases for m in c.paraphrase.meaning}
    labels |= {m.landmark for c in cases for m in c.paraphrase.meaning if m.landmark}
    return sorted(labels - {"here"})


def case_audio(case: SpokenCase, seed: int = 0) -> bytes:
    """The case spoken (and its noise mixed in)."""
    pcm = speak(case.paraphrase.text, case.voice, case.words_per_minute)
    return pcm if case.snr_db is None else with_noise(pcm, case.snr_db, seed)


def run_case(
    recognizer: Recognizer, case: SpokenCase, seed: int = 0, pcm: bytes | None = None
) -> CaseResult:
    """Speak (unless ``pcm`` is given), stream and parse one case."""
    pcm = case_audio(case, seed) if pcm is None else pcm
    chunk = int(CHUNK_S * 16_000) * 2
    with recognizer.stream() as stream:
        started = time.perf_counter()
        for start in range(0, len(pcm), chunk):
            stream.feed(pcm[start : start + chunk])
        fed = time.perf_counter() - started
        transcript = stream.finish()
        choice = best_understood(transcript.alternatives)
        closed = time.perf_counter() - started - fed
    audio_s = duration_s(pcm)
    latency = max(fed - audio_s, 0.0) + closed
    heard = transcript.best.text if transcript.best else ""
    meant = case.paraphrase.meaning
    spoken = _meanings(choice.alternative.text) if choice and choice.result.understood else ()
    reference = tokens(case.paraphrase.text)
    return CaseResult(
        case,
        heard,
        choice.alternative.text if choice else "",
        word_errors(reference, tokens(heard)),
        len(reference),
        spoken == meant,
        _meanings(case.paraphrase.text) == meant,
        latency,
        audio_s,
    )


def condition_of(case: SpokenCase) -> str:
    """The noise condition's name: "clean" or "20 dB SNR"."""
    return "clean" if case.snr_db is None else f"{case.snr_db:g} dB SNR"


def score(
    results: Sequence[CaseResult], group: Callable[[SpokenCase], str] = condition_of
) -> list[ConditionScores]:
    """Scores per group of cases (by default the noise condition, clean first); e.g.
    ``lambda c: f"{c.voice} {condition_of(c)}"`` for where the errors come from."""
    out = []
    for name in dict.fromkeys(group(r.case) for r in results):
        rows = [r for r in results if group(r.case) == name]
        latencies = np.array([r.latency_s for r in rows])
        out.append(
            ConditionScores(
                name,
                len(rows),
                sum(r.word_errors for r in rows) / max(sum(r.words for r in rows), 1),
                float(np.mean([r.spoken_correct for r in rows])),
                float(np.mean([r.typed_correct for r in rows])),
                float(np.percentile(latencies, 50)),
                float(np.percentile(latencies, 95)),
            )
        )
    return out


def run_benchmark(
    count: int,
    noise: Sequence[float | None] = NOISE_DB,
    progress: Callable[[CaseResult], None] | None = None,
    modes: Sequence[str] = ("held-out",),
) -> dict[str, list[CaseResult]]:
    """Every case of ``spoken_cases(count, noise)`` through one recognizer per mode; each
    clip is spoken once and decoded by every mode's recognizer in turn."""
    cases = spoken_cases(count, noise)
    recognizers = {mode: recognizer_for(mode, cases) for mode in modes}
    results: dict[str, list[CaseResult]] = {mode: [] for mode in modes}
    for seed, case in enumerate(cases):
        pcm = case_audio(case, seed)
        for mode, recognizer in recognizers.items():
            results[mode].append(run_case(recognizer, case, seed, pcm))
            if progress is not None:
                progress(results[mode][-1])
    return results


def word_errors(reference: Sequence[str], hypothesis: Sequence[str]) -> int:
    """Levenshtein distance in words (substitutions, insertions, deletions)."""
    previous = list(range(len(hypothesis) + 1))
    for i, word in enumerate(reference, start=1):
        current = [i]
        for j, other in enumerate(hypothesis, start=1):
            substitution = previous[j - 1] + (word != other)
            current.append(min(previous[j] + 1, current[j - 1] + 1, substitution))
        previous = current
    return previous[-1]


def _meanings(text: str) -> tuple[Meaning, ...]:
    result = parse(text)
    return tuple(Meaning.of(clause) for clause in result.clauses) if result.understood else ()

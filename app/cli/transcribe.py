"""Speech on the command line: ``transcribe`` a clip, ``bench-speech`` the recognizer.

``core.speech`` returns data; the text printed for it is formatted here.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from app.cli.language import format_parse

if TYPE_CHECKING:
    from core.speech.benchmark import ConditionScores
    from core.speech.transcript import Choice, Transcript


def _transcribe(args: argparse.Namespace) -> int:
    from core.speech.audio import read_wav
    from core.speech.recognizer import Recognizer
    from core.speech.transcript import best_understood

    pcm = read_wav(args.clip)
    transcript = Recognizer(args.vocabulary or ()).transcribe(pcm)
    choice = best_understood(transcript.alternatives)
    if args.json:
        payload = transcript.to_json() | {"choice": choice.to_json() if choice else None}
        print(json.dumps(payload, indent=1))
    else:
        print(format_transcript(transcript, choice))
    return 0 if choice is not None and choice.result.understood else 1


def _bench_speech(args: argparse.Namespace) -> int:
    from core.speech.benchmark import MODES, NOISE_DB, condition_of, run_benchmark, score
    from core.speech.synthesis import available

    missing = available()
    if missing:
        print(f"cannot synthesize speech: {missing}", file=sys.stderr)
        return 1
    noise = NOISE_DB if not args.clean_only else (None,)
    done = 0

    def progress(_: object) -> None:
        nonlocal done
        done += 1
        if args.verbose:
            print(f"  {done} clips decoded", file=sys.stderr)

    modes = MODES if args.lm == "both" else (args.lm,)
    runs = run_benchmark(args.count, noise, progress, modes)
    for index, (mode, results) in enumerate(runs.items()):
        if index:
            print()
        spoken = len(results) // len(noise)
        print(f"language model: {mode} ({_MODE_NOTES[mode]}); {spoken} sentences spoken")
        print(format_speech_scores(score(results)))
        if args.by_voice:
            print()
            print(format_speech_scores(score(results, lambda c: f"{c.voice} {condition_of(c)}")))
            print()
            print(format_speech_scores(score(results, lambda c: f"{c.words_per_minute} wpm")))
    return 0


_MODE_NOTES = {
    "held-out": "built without the spoken sentences and their forms",
    "in-domain": "built with them, as the live recognizer's model is",
}


def format_transcript(transcript: Transcript, choice: Choice | None) -> str:
    """The n-best, one a line with its confidence, then the chosen one's parse."""
    if choice is None:
        return f"heard nothing in {transcript.duration_s:.2f} s of audio"
    lines = [f"{len(transcript.alternatives)} alternative(s), {transcript.duration_s:.2f} s:"]
    for index, alternative in enumerate(transcript.alternatives):
        mark = "*" if index == choice.index else " "
        lines.append(
            f" {mark} {alternative.confidence:.2f} [{alternative.model}] {alternative.text}"
        )
    lines.append(format_parse(choice.result))
    return "\n".join(lines)


def format_speech_scores(scores: list[ConditionScores]) -> str:
    """One line per noise condition: WER, parse accuracy spoken/typed, latency."""
    lines = [
        f"{'condition':<22} {'n':>4} {'WER':>6} {'spoken':>7} {'typed':>6} {'ratio':>6} "
        f"{'p50 s':>6} {'p95 s':>6}"
    ]
    for s in scores:
        lines.append(
            f"{s.condition:<22} {s.utterances:>4} {s.word_error_rate:>6.3f} "
            f"{s.spoken_accuracy:>7.3f} {s.typed_accuracy:>6.3f} {s.spoken_over_typed:>6.3f} "
            f"{s.latency_p50_s:>6.2f} {s.latency_p95_s:>6.2f}"
        )
    return "\n".join(lines)


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register this group's subcommands."""
    clip = commands.add_parser(
        "transcribe", help="recognize a WAV clip offline: the n-best and the parse"
    )
    clip.add_argument("clip", help="a 16-bit PCM WAV file (any rate; mono or stereo)")
    clip.add_argument("--json", action="store_true", help="print JSON")
    clip.add_argument(
        "--vocabulary",
        nargs="*",
        metavar="LABEL",
        help="place labels the session has heard (they join the language model)",
    )
    clip.set_defaults(run=_transcribe)

    bench = commands.add_parser(
        "bench-speech",
        help="speak paraphrases with espeak-ng (clean, 20 and 10 dB SNR) and score recognition",
    )
    bench.add_argument(
        "--count",
        type=int,
        default=160,
        help="paraphrases per condition (at most the held-out set)",
    )
    bench.add_argument(
        "--lm",
        choices=("held-out", "in-domain", "both"),
        default="held-out",
        help="domain model without the spoken sentences (default), with them, or both in turn",
    )
    bench.add_argument("--clean-only", action="store_true", help="skip the noisy conditions")
    bench.add_argument("--verbose", action="store_true", help="progress on stderr")
    bench.add_argument(
        "--by-voice", action="store_true", help="also score per voice and condition, per speed"
    )
    bench.set_defaults(run=_bench_speech)

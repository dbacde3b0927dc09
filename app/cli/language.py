"""The language layer: ``parse``, ``eval-parser``, ``train-grounding``.

``core.language`` returns results as data; the text printed for them is formatted here.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from core.evaluation.stata_directions import DirectionsScores
    from core.language.parser import ParseResult
    from core.language.stata_phrases import PhraseScores
    from core.language.stata_sentences import ParserScores
    from core.language.training.fitting import GroundingFit


def _parse(args: argparse.Namespace) -> int:
    from core.language.parser import parse

    result = parse(" ".join(args.text))
    print(json.dumps(result.to_json(), indent=1) if args.json else format_parse(result))
    return 0 if result.understood else 1


def _eval_parser(args: argparse.Namespace) -> int:
    from core.language.stata_corpus import default_corpus_dir, read_corpus
    from core.language.stata_phrases import evaluate_phrases
    from core.language.stata_sentences import evaluate_parser

    folder = Path(args.corpus) if args.corpus else default_corpus_dir()
    sdcs = read_corpus(folder)
    print(f"corpus: {folder}\nsentence level:")
    print(format_sentence_scores(evaluate_parser(sdcs)))
    print(format_phrase_scores(evaluate_phrases(sdcs)))
    return 0


def _eval_directions(args: argparse.Namespace) -> int:
    from core.evaluation.stata_directions import evaluate_directions
    from core.evaluation.stata_floor import floor_map
    from core.language.grounding import GroundingModel, load_default
    from core.language.stata_corpus import default_corpus_dir, read_corpus

    folder = Path(args.corpus) if args.corpus else default_corpus_dir()
    model = GroundingModel.load(args.weights) if args.weights else load_default()
    scores = evaluate_directions(read_corpus(folder), floor_map(1), model)
    print(f"corpus: {folder}\n{format_directions_scores(scores)}")
    return 0


def _train_grounding(args: argparse.Namespace) -> int:
    from core.language.grounding import DEFAULT_WEIGHTS
    from core.language.training.corpus import build_corpus
    from core.language.training.fitting import fit_grounding

    out = Path(args.out) if args.out else DEFAULT_WEIGHTS
    corpus = build_corpus(args.seed)
    if len(corpus.train) == 0 or len(corpus.held_out) == 0:
        print("grounding corpus is empty: no sample tour worlds found")
        return 1
    fit = fit_grounding(corpus)
    fit.model.save(out)
    print(format_fit(fit, out))
    return 0


def format_parse(result: ParseResult) -> str:
    """One line per clause, or the reason the utterance was not understood."""
    if not result.understood:
        return f"not understood: {result.reason}"
    lines = [f"understood: {len(result.clauses)} clause(s)"]
    for clause in result.clauses:
        figure = f"{clause.figure} (type {clause.figure_type})"
        if clause.kind == "egocentric":
            lines.append(f"  egocentric: here is {figure}")
        else:
            hint = ", anticipatory hint" if clause.anticipatory_hint else ""
            lines.append(
                f"  allocentric: {figure} {clause.relation} "
                f"{clause.landmark} (type {clause.landmark_type}){hint}"
            )
    return "\n".join(lines)


def format_sentence_scores(scores: ParserScores) -> str:
    """The sentence-level scores, one fact a line."""
    relations = ", ".join(f"{relation} {count}" for relation, count in scores.gold_relations)
    return "\n".join(
        [
            f"annotated SDCs: {scores.sdcs}",
            f"evaluated (supported relation): {scores.evaluated} ({relations})",
            f"sentences: {scores.sentences}, with a parsed clause: {scores.sentences_with_clauses}",
            f"predicted allocentric clauses: {scores.predicted}",
            f"relation: precision {scores.relation_precision:.3f} recall "
            f"{scores.relation_recall:.3f} F1 {scores.relation_f1:.3f} "
            f"({scores.relation_hits} hits)",
            f"landmark: precision {scores.landmark_precision:.3f} recall "
            f"{scores.landmark_recall:.3f} F1 {scores.landmark_f1:.3f} "
            f"({scores.landmark_hits} hits of {scores.with_landmark} annotated landmarks)",
        ]
    )


def format_phrase_scores(scores: PhraseScores) -> str:
    """The phrase-level scores: counts, then relation and landmark lines."""

    def line(name: str, hits: int) -> str:
        return (
            f"  {name}: precision {scores.precision(hits):.3f} recall "
            f"{scores.recall(hits):.3f} F1 {scores.f1(hits):.3f} ({hits} hits)"
        )

    return "\n".join(
        [
            f"phrase level: {scores.evaluated} SDCs with a supported relation and a landmark "
            f"after it, {scores.understood} phrases understood",
            line("relation", scores.relation_hits),
            line("landmark", scores.landmark_hits),
        ]
    )


def format_directions_scores(scores: DirectionsScores) -> str:
    """The followers' scores on the Stata floor-1 directions, one follower a line."""
    relations = ", ".join(f"{relation} {count}" for relation, count in scores.relations)
    lines = [
        f"Stata floor 1: {scores.directions} directions, {scores.groundable_sdcs} SDCs whose "
        f"landmark the map tags, {scores.model_sdcs} with a model relation ({relations})",
        f"{'follower':<14} {'within 10 m':>11} {'in region':>10} {'median to goal':>15}",
    ]
    for f in scores.followers:
        lines.append(
            f"{f.name:<14} {f.success:>11.3f} {f.in_goal_region:>10.3f} {f.median_final_m:>13.1f} m"
        )
    lines.append(f"directions where G3 and distance only end apart: {scores.differing}")
    return "\n".join(lines)


def format_fit(fit: GroundingFit, out: Path) -> str:
    """Held-out accuracy per relation, model next to the distance-only rule."""
    lines = [
        f"grounding corpus (seed {fit.seed}): {fit.train_examples} training examples, "
        f"{fit.held_out_examples} held out (world {fit.held_out_world!r})",
        f"{'relation':<14} {'n':>5} {'model':>7} {'distance-only':>14}",
    ]
    for relation, n in fit.held_out_counts.items():
        model, rule = fit.model_accuracy[relation], fit.distance_only_accuracy[relation]
        lines.append(f"{relation:<14} {n:>5} {model:>7.3f} {rule:>14.3f}")
    human = fit.human_accuracy
    if human["model"] is not None:
        lines.append(
            f"held-out guide narration: model {human['model']:.3f}, "
            f"distance-only {human['distance_only']:.3f}"
        )
    lines.append(f"weights written to {out}")
    return "\n".join(lines)


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register this group's subcommands."""
    words = commands.add_parser("parse", help="parse an utterance into spatial description clauses")
    words.add_argument("text", nargs="+", help="the utterance")
    words.add_argument("--json", action="store_true", help="print JSON")
    words.set_defaults(run=_parse)

    evaluate = commands.add_parser(
        "eval-parser",
        help="score the parser on the Stata route-direction corpus (annotated SDC spans)",
    )
    evaluate.add_argument("--corpus", help="corpus folder (default: the shipped copy)")
    evaluate.set_defaults(run=_eval_parser)

    directions = commands.add_parser(
        "eval-directions",
        help="follow the Stata floor-1 route directions with the G3 model and a "
        "distance-only rule on the real map; score the end against the goal region",
    )
    directions.add_argument("--corpus", help="corpus folder (default: the shipped copy)")
    directions.add_argument("--weights", help="grounding weights (default: the shipped ones)")
    directions.set_defaults(run=_eval_directions)

    train = commands.add_parser(
        "train-grounding",
        help="generate the grounding corpus, train the G3 model, print held-out accuracy",
    )
    train.add_argument(
        "--out",
        help="weights file to write (default: the shipped weights the engine loads)",
    )
    train.add_argument("--seed", type=int, default=0)
    train.set_defaults(run=_train_grounding)

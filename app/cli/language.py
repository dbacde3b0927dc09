"""The language layer: ``parse``, ``eval-parser``, ``train-grounding``."""

from __future__ import annotations

import argparse
from pathlib import Path


def _parse(args: argparse.Namespace) -> int:
    from core.language.parser import main_parse

    code, text = main_parse(" ".join(args.text), args.json)
    print(text)
    return code


def _eval_parser(args: argparse.Namespace) -> int:
    from core.language.stata_corpus import main_eval

    code, text = main_eval(Path(args.corpus) if args.corpus else None)
    print(text)
    return code


def _train_grounding(args: argparse.Namespace) -> int:
    from core.language.training.fitting import main_train

    code, text = main_train(Path(args.out), seed=args.seed)
    print(text)
    return code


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

    train = commands.add_parser(
        "train-grounding",
        help="generate the grounding corpus, train the G3 model, print held-out accuracy",
    )
    train.add_argument(
        "--out",
        default="core/language/training/grounding_weights.json",
        help="weights file to write",
    )
    train.add_argument("--seed", type=int, default=0)
    train.set_defaults(run=_train_grounding)

"""The parser's sentence-level score on the Stata corpus (``core.language.stata_corpus``).

Only SDCs whose annotated relation maps to a supported
relation (``canonical_relation(span) is not None``) are scored. Each is scored in the
sentence that contains its relation span (sentences end at . ! ? or a line break). The
sentence is cut by the parser's own segmenter and every segment the parser can read adds
its allocentric clauses as predictions; unreadable segments add nothing. Per sentence,
predictions and annotated SDCs are matched one to one:

* relation hit: the predicted canonical relation equals ``canonical_relation(span)``;
* landmark hit: the canonical labels are equal, or the Jaccard overlap of their word sets
  is at least 0.5, not counting articles and the function words of ``_FUNCTION_WORDS``
  ("on", "of", "left", ...). Only SDCs with an annotated landmark count here.

Precision = hits / predicted clauses, recall = hits / annotated SDCs (0 when a count is 0).
Most directions are imperative ("walk through the door"), which the parser refuses on
purpose, so recall is expected to be low.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass

from core.language.lexicon import ARTICLES, canonical_label, canonical_relation, tokens
from core.language.parser import Clause, read_segment
from core.language.segments import split_segments
from core.language.stata_corpus import AnnotatedSDC, Span

LANDMARK_OVERLAP = 0.5
# Not counted in the landmark overlap: they say where, not which place ("on the right").
_FUNCTION_WORDS = frozenset(
    {
        "on",
        "in",
        "of",
        "to",
        "at",
        "with",
        "for",
        "from",
        "and",
        "or",
        "your",
        "my",
        "this",
        "that",
        "left",
        "right",
        "hand",
        "side",
    }
)
_SENTENCE = re.compile(r"[^.!?\n]+[.!?]*")


@dataclass(frozen=True)
class ParserScores:
    """How well the parser recovers annotated relations and landmarks."""

    sdcs: int  # all annotated SDCs read
    evaluated: int  # those whose relation is supported
    with_landmark: int  # evaluated SDCs with an annotated landmark
    sentences: int  # sentences holding an evaluated SDC
    sentences_with_clauses: int
    predicted: int  # allocentric clauses the parser produced in those sentences
    relation_hits: int
    landmark_hits: int
    gold_relations: tuple[tuple[str, int], ...]

    @property
    def relation_precision(self) -> float:
        return _ratio(self.relation_hits, self.predicted)

    @property
    def relation_recall(self) -> float:
        return _ratio(self.relation_hits, self.evaluated)

    @property
    def relation_f1(self) -> float:
        return _f1(self.relation_precision, self.relation_recall)

    @property
    def landmark_precision(self) -> float:
        return _ratio(self.landmark_hits, self.predicted)

    @property
    def landmark_recall(self) -> float:
        return _ratio(self.landmark_hits, self.with_landmark)

    @property
    def landmark_f1(self) -> float:
        return _f1(self.landmark_precision, self.landmark_recall)


def evaluate_parser(sdcs: list[AnnotatedSDC]) -> ParserScores:
    """Relation and landmark precision/recall of the parser on the supported SDCs."""
    scored = [sdc for sdc in sdcs if canonical_relation(sdc.relation) is not None]
    by_sentence: dict[tuple[str, int, str, Span], list[AnnotatedSDC]] = {}
    for sdc in scored:
        key = (sdc.source, sdc.subject, sdc.route, _sentence_of(sdc.text, sdc.relation_span[0]))
        by_sentence.setdefault(key, []).append(sdc)
    predicted = relation_hits = landmark_hits = with_clauses = 0
    for (_, _, _, (start, end)), gold in by_sentence.items():
        clauses = read_leniently(gold[0].text[start:end])
        predicted += len(clauses)
        with_clauses += bool(clauses)
        relation_hits += _relation_hits(clauses, gold)
        landmark_hits += _landmark_hits(clauses, [sdc for sdc in gold if sdc.landmark.strip()])
    counts = Counter(r for sdc in scored if (r := canonical_relation(sdc.relation)) is not None)
    return ParserScores(
        len(sdcs),
        len(scored),
        sum(1 for s in scored if s.landmark.strip()),
        len(by_sentence),
        with_clauses,
        predicted,
        relation_hits,
        landmark_hits,
        tuple(sorted(counts.items(), key=lambda item: -item[1])),
    )


def read_leniently(sentence: str) -> list[Clause]:
    """The allocentric clauses of the segments the parser can read; the rest add nothing.
    A clause whose landmark is where the guide stands ("you'll see the lab on your right")
    names no landmark to compare with the annotations' and is left out too."""
    clauses: list[Clause] = []
    previous = None
    for words in split_segments(sentence):
        read = read_segment(words, previous)
        previous = read if isinstance(read, Clause) else None
        if isinstance(read, Clause) and read.kind == "allocentric" and not read.landmark_deictic:
            clauses.append(read)
    return clauses


def landmarks_match(predicted: str, annotated: str) -> bool:
    """Same canonical label, or word-set Jaccard overlap >= ``LANDMARK_OVERLAP``."""
    a, b = canonical_label(predicted), canonical_label(annotated)
    if a == b:
        return bool(a)
    words_a, words_b = _content_words(a), _content_words(b)
    union = words_a | words_b
    return bool(union) and len(words_a & words_b) / len(union) >= LANDMARK_OVERLAP


def _relation_hits(clauses: list[Clause], gold: list[AnnotatedSDC]) -> int:
    wanted = Counter(canonical_relation(sdc.relation) for sdc in gold)
    found = Counter(clause.relation for clause in clauses)
    return sum(min(count, found[relation]) for relation, count in wanted.items())


def _landmark_hits(clauses: list[Clause], gold: list[AnnotatedSDC]) -> int:
    unused = list(clauses)
    hits = 0
    for sdc in gold:
        match = next((c for c in unused if landmarks_match(c.landmark or "", sdc.landmark)), None)
        if match is not None:
            unused.remove(match)
            hits += 1
    return hits


def _sentence_of(text: str, offset: int) -> Span:
    for match in _SENTENCE.finditer(text):
        if match.start() <= offset < match.end():
            return match.span()
    return (0, len(text))


def _content_words(label: str) -> set[str]:
    return {word for word in tokens(label) if word not in ARTICLES | _FUNCTION_WORDS}


def _ratio(hits: int, total: int) -> float:
    return hits / total if total else 0.0


def _f1(precision: float, recall: float) -> float:
    return 2 * precision * recall / (precision + recall) if precision + recall else 0.0

"""Phrase-level scores on the Stata corpus: does the parser read each annotated spatial
phrase ("through the door near the elevators") into the right relation and landmark?

The sentence-level score (``stata_sentences.evaluate_parser``) asks the parser to read
whole route directions, which are mostly imperatives it refuses by design. This one
isolates what the engine needs from real language: each SDC's own text from the start of
its relation span to the end of its landmark span is put in the copular frame
"the place is <phrase>" and parsed. A relation hit is an equal canonical relation; a
landmark hit is ``stata_sentences.landmarks_match``. Precision counts hits over the
phrases the parser understood, recall over all evaluated SDCs.
"""

from __future__ import annotations

from dataclasses import dataclass

from core.language.lexicon import canonical_relation
from core.language.parser import parse
from core.language.stata_corpus import AnnotatedSDC
from core.language.stata_sentences import landmarks_match

FRAME = "the place is "


@dataclass(frozen=True)
class PhraseScores:
    """Phrases scored (``evaluated``), read (``understood``) and their hits."""

    evaluated: int
    understood: int
    relation_hits: int
    landmark_hits: int

    def precision(self, hits: int) -> float:
        """``hits`` over the phrases understood (0 when none was)."""
        return hits / self.understood if self.understood else 0.0

    def recall(self, hits: int) -> float:
        """``hits`` over the phrases evaluated (0 when none was)."""
        return hits / self.evaluated if self.evaluated else 0.0

    def f1(self, hits: int) -> float:
        """Harmonic mean of ``precision(hits)`` and ``recall(hits)``."""
        precision, recall = self.precision(hits), self.recall(hits)
        return 2 * precision * recall / (precision + recall) if precision + recall else 0.0


def spatial_phrase(sdc: AnnotatedSDC) -> str | None:
    """The SDC's text from its relation to the end of its landmark, or None."""
    (r_start, _), (l_start, l_end) = sdc.relation_span, sdc.landmark_span
    if l_end <= l_start or l_start < r_start:
        return None
    return sdc.text[r_start:l_end].replace("\n", " ")


def evaluate_phrases(sdcs: list[AnnotatedSDC]) -> PhraseScores:
    """Score relation and landmark extraction on every supported SDC's spatial phrase."""
    evaluated = understood = relation_hits = landmark_hits = 0
    for sdc in sdcs:
        phrase = spatial_phrase(sdc)
        if phrase is None or canonical_relation(sdc.relation) is None:
            continue
        evaluated += 1
        result = parse(FRAME + phrase)
        clauses = [c for c in result.clauses if c.kind == "allocentric"]
        if not result.understood or not clauses:
            continue
        understood += 1
        relation_hits += clauses[0].relation == canonical_relation(sdc.relation)
        landmark_hits += landmarks_match(clauses[0].landmark or "", sdc.landmark)
    return PhraseScores(evaluated, understood, relation_hits, landmark_hits)

"""A finished pocketsphinx search read as alternatives with confidences.

The best path's confidence is the mean posterior probability of its words in the word
lattice (pocketsphinx computes them with ``bestpath``; silences and fillers are left out):
near 1 when the lattice holds nothing else, low when many paths compete. The n-best
alternatives after it share what is left, ``1 - best``, in proportion to
``RANK_DECAY ** rank``: the decoder scores them in units that are not probabilities, so
their order is all that is used.
"""

from __future__ import annotations

from dataclasses import replace

import pocketsphinx

from core.speech.language_model import COMPOUND
from core.speech.transcript import Alternative, Model

RANK_DECAY = 0.5
_NOT_WORDS = ("<s>", "</s>", "<sil>", "[NOISE]", "<unk>")


def read_hypotheses(
    decoder: pocketsphinx.Decoder, nbest: int, model: Model
) -> tuple[Alternative, ...]:
    """Distinct hypotheses of the last utterance, best first, at most ``nbest``."""
    hypothesis = decoder.hyp()
    if hypothesis is None or not hypothesis.hypstr.strip():
        return ()
    best = _words(hypothesis.hypstr)
    texts = [best]
    for other in decoder.nbest():
        if len(texts) >= nbest:
            break
        text = _words(other.hypstr)
        if text and text not in texts:
            texts.append(text)
    confidence = word_posterior(decoder)
    weights = [RANK_DECAY**rank for rank in range(1, len(texts))]
    total = sum(weights) or 1.0
    rest = [(1.0 - confidence) * weight / total for weight in weights]
    return tuple(Alternative(text, share, model) for text, share in zip(texts, [confidence, *rest]))


def word_posterior(decoder: pocketsphinx.Decoder) -> float:
    """Mean lattice posterior of the best path's words, in [0, 1] (0 with no words)."""
    posteriors = [
        min(max(float(segment.prob), 0.0), 1.0)
        for segment in decoder.seg()
        if segment.word.split("(")[0] not in _NOT_WORDS and not segment.word.startswith("[")
    ]
    return sum(posteriors) / len(posteriors) if posteriors else 0.0


def _words(hypothesis: str) -> str:
    """A hypothesis as words: the language model's joined places ("robotics_lab") split."""
    return hypothesis.replace(COMPOUND, " ").strip()


def acoustic_score(decoder: pocketsphinx.Decoder) -> int:
    """The acoustic log-likelihood of the last utterance's best path (its segments' sum, in
    the decoder's log base; comparable between searches of one acoustic model on one clip;
    0 when the search ended without a path, as a grammar's may)."""
    return sum(int(segment.ascore) for segment in decoder.seg() or ())


def merged(
    leader: tuple[Alternative, ...], other: tuple[Alternative, ...]
) -> tuple[Alternative, ...]:
    """``leader``'s n-best, then ``other``'s alternatives it lacks; the leader's best keeps
    its confidence and the rest of the mass (``1 - best``) is halved between the leader's
    others and ``other``'s (in their own proportions), so the total stays at most 1."""
    if not leader:
        return other
    best, texts = leader[0], {a.text for a in leader}
    rest = [a for a in other if a.text not in texts]
    share = 0.5 if rest and len(leader) > 1 else (0.0 if rest else 1.0)
    left = 1.0 - best.confidence
    rest_total = sum(a.confidence for a in rest) or 1.0
    out = [best, *(replace(a, confidence=a.confidence * share) for a in leader[1:])]
    out += [replace(a, confidence=left * (1 - share) * a.confidence / rest_total) for a in rest]
    return tuple(out)

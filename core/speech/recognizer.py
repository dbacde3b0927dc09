"""Offline recognition with pocketsphinx: the domain model first, the general one behind it.

The domain search is the trigram model of ``core.speech.language_model`` over this
session's places, in one pocketsphinx ``Decoder`` (the English acoustic model the wheel
ships, and of its dictionary only the model's words: ``core.speech.dictionary``); a clip is
decoded with it while it arrives. When none of its n-best is understood by the parser, the
same audio is decoded again by a second decoder with the general English model and its
n-best appended, so speech outside the forms still reaches the guide as words. That decoder
is made at the first fallback (loading the whole dictionary and the general model took
~0.5 s of the recognizer's start; making a decoder reseeds the dither's
generator, which sphinxbase keeps one of per process, so the audio after a first fallback
is dithered as a fresh process would). Its search is narrower than pocketsphinx's defaults
(``FALLBACK_BEAMS``): the fallback is what the slowest utterances wait for. Decoding the
general model alongside, as the audio arrives, was tried and measured: on 40 clean
benchmark clips in one run the same accuracy (0.75) and WER, latency p50/p95 0.07/1.04 s
against 0.02/0.10 s for this (the second decoder's CPU is spent on every utterance, and
under load it falls behind the audio). ``grammar=True`` adds a third decoder fed alongside
the domain one, with the finite-state grammar of ``core.speech.grammar`` (the parser's
constructions over the same places); of the two n-bests the one whose best path the parser
understands comes first (both: the better acoustic score). It is off by default
(``USE_GRAMMAR``: a few more clips understood for a much slower search). A decoder is not
thread-safe: every utterance holds the recognizer's lock.
"""

from __future__ import annotations

import logging
import tempfile
import threading
from collections.abc import Collection, Iterable
from pathlib import Path

import numpy as np
import pocketsphinx

from core.language.parser import parse
from core.speech.audio import check_pcm, duration_s, with_floor
from core.speech.dictionary import DomainWords, known
from core.speech.grammar import build_grammar
from core.speech.hypotheses import acoustic_score, merged, read_hypotheses
from core.speech.language_model import DomainModel, build_model
from core.speech.transcript import Alternative, Transcript

logger = logging.getLogger(__name__)

NBEST = 10
DOMAIN = "domain"
GRAMMAR = "grammar"
# decode the parser's grammar (core.speech.grammar) beside the n-gram domain model: off,
# since on 64 held-out clean benchmark clips (one run, before/after at once) it raised parse
# accuracy 0.516 -> 0.562 but latency p50/p95 from 0.02/0.99 s to 6.12/18.22 s; with the
# narrower search below, on all 128 held-out sentences at once with HEAD: clean 0.570 ->
# 0.562, 20 dB 0.539 both, 10 dB 0.391 -> 0.430, WER worse in all three, p95 1.13 -> 1.71 s
USE_GRAMMAR = False
# its search: pocketsphinx's default beams took 30-70 s on one 4 s clip of this grammar;
# 64 held-out clean clips in one run: maxhmmpf 1000 (beams 1e-30, wbeam 1e-20) accuracy
# 0.578, latency p50/p95 0.87/5.22 s; these 0.562, 0.42/1.75 s
GRAMMAR_BEAMS = {"beam": 1e-25, "pbeam": 1e-25, "wbeam": 1e-15, "maxhmmpf": 500}
# The general model's fallback search, narrower than pocketsphinx's defaults (beam and
# pbeam 1e-48, wbeam 7e-29, 30000 HMMs a frame): on the 18 fallbacks of 64 held-out clean
# benchmark clips it took 0.6-0.9 s instead of 1.3-2.7 s, with words no worse to correct.
FALLBACK_BEAMS = {"beam": 1e-40, "pbeam": 1e-40, "wbeam": 1e-24, "maxhmmpf": 8000}


class Recognizer:
    """Decodes 16 kHz mono 16-bit PCM into a ``Transcript`` (n-best with confidences)."""

    def __init__(
        self,
        vocabulary: Iterable[str] = (),
        nbest: int = NBEST,
        held_out: Collection[str] = (),
        compound: bool = True,
        fallback_beams: dict[str, float] | None = None,
        grammar: bool | None = None,
    ) -> None:
        """``held_out``: forms and sentences the domain model must not learn (the speech
        benchmark's, so that it scores phrasing the model has not seen); ``compound``:
        several-word places are single words of the domain model (``build_model``);
        ``fallback_beams``: the general model's search (default ``FALLBACK_BEAMS``; ``{}``:
        pocketsphinx's defaults); ``grammar``: also decode with the grammar of the parser's
        constructions over the session's places, in a third decoder fed alongside (default
        ``USE_GRAMMAR``)."""
        self.compound = compound
        self.nbest = nbest
        self.held_out = frozenset(held_out)
        self.lock = threading.Lock()
        # bestpath: word posteriors for confidences; no flat-lexicon pass: a third of the
        # time for the same accuracy on the speech benchmark; dither (seeded: the same clips
        # in the same order give the same words) so digital silence does not upset the
        # features
        self.decoder = _domain_decoder()
        self._words = DomainWords(self.decoder)
        # the fallback's own decoder, so its search can be narrower than the domain one's;
        # made when first needed (``general``)
        self._fallback_beams = FALLBACK_BEAMS if fallback_beams is None else fallback_beams
        self._general: pocketsphinx.Decoder | None = None
        use_grammar = USE_GRAMMAR if grammar is None else grammar
        self.grammar = _decoder(**GRAMMAR_BEAMS) if use_grammar else None
        self._vocabulary: frozenset[str] = frozenset()
        self.model: DomainModel = self._load(vocabulary)

    @property
    def vocabulary(self) -> frozenset[str]:
        """The session labels the domain model was built with."""
        return self._vocabulary

    @property
    def general(self) -> pocketsphinx.Decoder:
        """The general English model's decoder, loaded on the first fallback (a session
        whose speech is all in the forms never loads it)."""
        if self._general is None:
            self._general = _decoder(fwdflat=False, **self._fallback_beams)
        return self._general

    def set_vocabulary(self, vocabulary: Iterable[str]) -> bool:
        """Rebuild the domain model when labels were heard that it lacks; True if rebuilt.
        The labels in sorted order: the model's sentences depend on the places' order, and
        a set's order on the process (string hashing), so the same labels heard gave other
        models, and other words, from one run to the next."""
        labels = frozenset(vocabulary)
        if labels <= self._vocabulary:
            return False
        with self.lock:
            self.model = self._load(sorted(labels | self._vocabulary))
        return True

    def transcribe(self, pcm: bytes) -> Transcript:
        """The n-best of one whole clip (normalized over the whole of it, not as it comes:
        on the spoken sample tour's first clips the live estimate had not settled)."""
        with self.stream() as stream:
            stream.feed(pcm, full_utt=True)
            return stream.finish()

    def stream(self) -> Stream:
        """An utterance decoded while it is fed in chunks (push-to-talk); use it in ``with``."""
        return Stream(self)

    def _load(self, vocabulary: Iterable[str]) -> DomainModel:
        decoder = self.decoder
        model = build_model(vocabulary, known, self.held_out, self.compound)
        # the words the model says, compounds included (pronounced as their parts in turn)
        self._words.hold({word for sentence in model.sentences for word in sentence.split()})
        if model.unknown_words:
            logger.info("not in the pronouncing dictionary: %s", ", ".join(model.unknown_words))
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "domain.arpa"
            path.write_text(model.arpa)
            language_model = pocketsphinx.NGramModel(decoder.config, decoder.logmath, str(path))
        decoder.add_lm(DOMAIN, language_model)
        if self.grammar is not None:
            grammar_decoder = self.grammar
            grammar = build_grammar(
                vocabulary, lambda word: grammar_decoder.lookup_word(word) is not None
            )
            grammar_decoder.add_jsgf_string(GRAMMAR, grammar.jsgf())
            grammar_decoder.activate_search(GRAMMAR)
        self._vocabulary = frozenset(vocabulary)
        return model


def _domain_decoder() -> pocketsphinx.Decoder:
    """The domain search's decoder: no language model and no words yet (``DomainWords``
    adds a model's words before it is added)."""
    with tempfile.TemporaryDirectory() as folder:
        empty = Path(folder) / "empty.dict"
        empty.write_text("")
        return _decoder(fwdflat=False, lm=None, dict=str(empty))


def _decoder(**search: float | bool | str | None) -> pocketsphinx.Decoder:
    """A pocketsphinx decoder as every search here uses it (bestpath, seeded dither, quiet),
    with ``search``'s options on top."""
    return pocketsphinx.Decoder(bestpath=True, dither=True, seed=1, loglevel="FATAL", **search)


class Stream:
    """One utterance: decoded with the domain model chunk by chunk as ``feed`` gets them,
    so ``finish`` at the end of speech only closes the search. Holds the recognizer's
    lock from entering to leaving the ``with`` block."""

    def __init__(self, recognizer: Recognizer) -> None:
        self._recognizer = recognizer
        self._chunks: list[bytes] = []
        self._open = False
        self._rng = np.random.default_rng(0)  # the same clip gives the same words

    def __enter__(self) -> Stream:
        self._recognizer.lock.acquire()
        decoder = self._recognizer.decoder
        decoder.activate_search(DOMAIN)
        decoder.start_utt()
        if self._recognizer.grammar is not None:
            self._recognizer.grammar.start_utt()
        self._open = True
        return self

    def __exit__(self, *exc: object) -> None:
        if self._open:
            self._recognizer.decoder.end_utt()
            if self._recognizer.grammar is not None:
                self._recognizer.grammar.end_utt()
            self._open = False
        self._recognizer.lock.release()

    def feed(self, pcm: bytes, full_utt: bool = False) -> None:
        """Decode a chunk of 16-bit PCM (an ``AudioError`` if it splits a sample);
        ``full_utt``: the chunk is the whole utterance (normalized over all of it)."""
        check_pcm(pcm)
        pcm = with_floor(pcm, self._rng)
        self._chunks.append(pcm)
        self._recognizer.decoder.process_raw(pcm, full_utt=full_utt)
        if self._recognizer.grammar is not None:
            self._recognizer.grammar.process_raw(pcm, full_utt=full_utt)

    @property
    def duration_s(self) -> float:
        """Seconds of audio fed so far."""
        return sum(duration_s(chunk) for chunk in self._chunks)

    def finish(self) -> Transcript:
        """The transcript: the domain n-best (merged with the grammar's when it is on, the
        better understood one first), then the general model's when none of the n-gram
        model's is understood (the audio decoded again)."""
        decoder, nbest = self._recognizer.decoder, self._recognizer.nbest
        grammar_decoder = self._recognizer.grammar
        self._open = False
        decoder.end_utt()
        if grammar_decoder is not None:
            grammar_decoder.end_utt()
        alternatives = read_hypotheses(decoder, nbest, "domain")
        # the fallback when the n-gram model heard nothing the parser reads: the grammar
        # fits any speech to its forms, so it cannot tell what is outside them
        fallback = not any(parse(alternative.text).understood for alternative in alternatives)
        if grammar_decoder is not None:
            alternatives = _with_grammar(
                alternatives,
                acoustic_score(decoder),
                read_hypotheses(grammar_decoder, nbest, "domain"),
                acoustic_score(grammar_decoder),
            )
        if fallback:
            general_decoder = self._recognizer.general
            general_decoder.start_utt()
            general_decoder.process_raw(b"".join(self._chunks), full_utt=True)
            general_decoder.end_utt()
            texts = {alternative.text for alternative in alternatives}
            general = read_hypotheses(general_decoder, nbest, "general")
            alternatives += tuple(a for a in general if a.text not in texts)
        return Transcript(alternatives, self.duration_s)


def _with_grammar(
    domain: tuple[Alternative, ...],
    domain_score: int,
    grammar: tuple[Alternative, ...],
    grammar_score: int,
) -> tuple[Alternative, ...]:
    """Both n-bests, the one leading whose best path the parser understands (when both
    do: the better acoustic score of the two best paths, one acoustic model on one clip)."""
    understood = [bool(a) and parse(a[0].text).understood for a in (domain, grammar)]
    grammar_leads = understood[1] and (not understood[0] or grammar_score > domain_score)
    return merged(grammar, domain) if grammar_leads else merged(domain, grammar)

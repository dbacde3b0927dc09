"""A tour's spoken narration: utterances that name an audio clip (tour format version 2),
transcribed when the tour is read, and the clips made for a sample tour.

``ClipTranscriber`` turns such an utterance into what a session records for speech: the
recognizer's n-best as ``alternatives``, the one the engine acts on (``best_understood``)
as ``text`` and ``chosen``, its ``confidence``; the written ``meaning`` is kept and the
clip reference dropped (the message says what was heard: a tour written from the messages
read is whole without the clips). Like a session, the recognizer learns the places named
so far: each chosen parse's labels join its language model before the next clip. The text
the tour file carries for a clip (the narration as written) is replaced by what was heard.

``make_clips`` speaks a narration with espeak-ng into small WAV files (8 kHz would lose the
consonants; 16 kHz mono is what the recognizer takes), for ``make-tours``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from core.speech.audio import AudioError, read_wav, write_wav
from core.speech.recognizer import Recognizer
from core.speech.synthesis import speak
from core.speech.transcript import best_understood
from core.tours.format import (
    MAX_ALTERNATIVE_CHARS,
    MAX_ALTERNATIVES,
    SpokenAlternative,
    UtteranceMessage,
)


class ClipTranscriber:
    """Transcribes the clips of one tour (paths relative to ``folder``), in tour order."""

    def __init__(self, folder: Path, vocabulary: Sequence[str] = ()) -> None:
        self.folder = folder
        self.labels: set[str] = set(vocabulary)
        self._recognizer: Recognizer | None = None

    def transcribe(self, message: UtteranceMessage) -> UtteranceMessage:
        """``message`` (with ``audio``) as the speech utterance its clip is heard as."""
        if message.audio is None:
            return message
        if self._recognizer is None:  # loaded on the first clip: tours without clips never load it
            self._recognizer = Recognizer(sorted(self.labels))
        self._recognizer.set_vocabulary(self.labels)
        clip = (self.folder / message.audio).resolve()
        if not clip.is_relative_to(self.folder.resolve()):  # a tour (an upload) names its own
            raise AudioError(f"{message.audio}: a clip must lie in the tour's folder")
        transcript = self._recognizer.transcribe(read_wav(clip))
        heard = [
            SpokenAlternative(text=a.text, confidence=round(a.confidence, 4), model=a.model)
            for a in transcript.alternatives
            if len(a.text) <= MAX_ALTERNATIVE_CHARS
        ][:MAX_ALTERNATIVES]
        fields: dict[str, Any] = {"source": "speech", "alternatives": heard, "audio": None}
        choice = best_understood(transcript.alternatives[: len(heard)])
        if choice is None:
            fields["text"] = ""  # heard nothing: an utterance the parser refuses
        else:
            fields |= {
                "text": choice.alternative.text,
                "chosen": choice.index,
                "confidence": heard[choice.index].confidence,
            }
            for clause in choice.result.clauses if choice.result.understood else ():
                self.labels.add(clause.figure)
                if clause.landmark and not clause.landmark_deictic:
                    self.labels.add(clause.landmark)
        return UtteranceMessage.model_validate(message.model_dump() | fields)


def make_clips(
    texts: Sequence[str], folder: Path, names: Sequence[str], voice: str, words_per_minute: int
) -> None:
    """Speak each of ``texts`` into ``folder / name`` (16 kHz mono WAV)."""
    for text, name in zip(texts, names, strict=True):
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        write_wav(folder / name, speak(text, voice, words_per_minute))

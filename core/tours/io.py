"""Streaming reader and writer for tour files (see ``core.tours.format``).

Reading holds one line at a time, so memory stays constant however long the tour is.
Writing is deterministic (gzip with a zero mtime and no file name), so the same messages
give the same bytes and a file read and written again is unchanged.
"""

from __future__ import annotations

import gzip
import io
import json
import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from pydantic import ValidationError

from core.errors import TourFormatError
from core.tours.format import (
    AUDIO_VERSION,
    MESSAGE_ADAPTER,
    Message,
    ScanMessage,
    TourHeader,
    UtteranceMessage,
)

GZIP_MAGIC = b"\x1f\x8b"


def _open_text(path: Path) -> tuple[IO[str], IO[bytes]]:
    """The file as text, gunzipped if it is gzip, and the file itself (close both)."""
    raw = path.open("rb")
    try:
        compressed = raw.read(2) == GZIP_MAGIC
        raw.seek(0)
        binary = gzip.GzipFile(fileobj=raw, mode="rb") if compressed else raw
        return io.TextIOWrapper(binary, encoding="utf-8"), raw
    except OSError:
        raw.close()
        raise


def count_messages(path: str | Path) -> int:
    """Message lines in a tour file, counted without parsing them."""
    file, raw = _open_text(Path(path))
    with raw, file:
        return max(sum(1 for line in file if line.strip()) - 1, 0)


def describe_validation_error(error: ValidationError, type_name: str | None = None) -> str:
    """One line naming each wrong field: ``scan: ranges.3: Input should be a valid number``."""
    parts = []
    for item in error.errors()[:3]:
        location = ".".join(str(p) for p in item["loc"] if p != type_name)
        parts.append(f"{location}: {item['msg']}" if location else item["msg"])
    more = len(error.errors()) - 3
    text = "; ".join(parts) + (f" (and {more} more)" if more > 0 else "")
    return f"{type_name}: {text}" if type_name else text


def parse_header(line: str, path: str | Path | None = None, line_number: int = 1) -> TourHeader:
    """Parse and validate a header line; raises TourFormatError naming file and line."""
    data = _decode(line, path, line_number)
    if data.get("type") != "header":
        raise TourFormatError(
            path,
            line_number,
            f"the first line must be a header (type 'header'), got type {data.get('type')!r}",
        )
    try:
        return TourHeader.model_validate(data)
    except ValidationError as error:
        raise TourFormatError(
            path, line_number, describe_validation_error(error, "header")
        ) from error


def parse_message(line: str, path: str | Path | None = None, line_number: int = 0) -> Message:
    """Parse and validate one message line; raises TourFormatError naming file and line.

    A line is parsed and validated in one pass, from its text (``validate_json``: half
    the time of ``json.loads`` then ``validate_python``, the same messages to the bit on
    every sample tour). A line that pass refuses goes the two-step way, which accepts
    exactly what it always has (``json.loads`` also takes a lone surrogate escape) and
    names what is wrong as it always has.
    """
    try:
        return MESSAGE_ADAPTER.validate_json(line)
    except ValidationError:
        pass
    data = _decode(line, path, line_number)
    try:
        return MESSAGE_ADAPTER.validate_python(data)
    except ValidationError as error:
        kind = data.get("type")
        name = kind if isinstance(kind, str) else None
        raise TourFormatError(path, line_number, describe_validation_error(error, name)) from error


def _decode(line: str, path: str | Path | None, line_number: int) -> dict:
    try:
        data = json.loads(line)
    except json.JSONDecodeError as error:
        raise TourFormatError(
            path, line_number, f"not valid JSON ({error.msg} at column {error.colno})"
        ) from error
    if not isinstance(data, dict):
        raise TourFormatError(path, line_number, "a line must be a JSON object")
    return data


class TourReader:
    """Reads a tour file lazily: ``header`` at once, messages on iteration.

    Checks, per line: valid JSON, a known ``type``, every field valid, time non-decreasing,
    and scans with the header's beam count (or their own ``laser``'s, which the model
    checks). An utterance naming an ``audio`` clip (version 2) is yielded as heard
    (``core.speech.tour_clips``: its n-best, no clip) unless ``transcribe`` is False (then
    as written, so reading and writing back keeps such a file byte for byte). Iterate
    once; use as a context manager.
    """

    def __init__(self, path: str | Path, transcribe: bool = True) -> None:
        self.path = Path(path)
        self.transcribe = transcribe
        self._clips: Any = None
        try:
            self._file, self._raw = _open_text(self.path)
            self._size = os.fstat(self._raw.fileno()).st_size
        except OSError as error:
            raise TourFormatError(self.path, None, f"cannot open: {error.strerror}") from error
        self._line_number = 1
        try:
            first = self._read_line()
            if first is None:
                raise TourFormatError(self.path, 1, "empty file: a tour starts with a header line")
            self.header = parse_header(first, self.path, 1)
        except TourFormatError:  # nothing left open
            self.close()
            raise

    def _read_line(self) -> str | None:
        try:
            line = self._file.readline()
        except (OSError, EOFError, UnicodeDecodeError) as error:
            raise TourFormatError(self.path, self._line_number, f"unreadable ({error})") from error
        return line if line else None

    def __iter__(self) -> Iterator[Message]:
        last_t = float("-inf")
        beams = self.header.laser.beam_count
        while (line := self._read_line()) is not None:
            self._line_number += 1
            if line.isspace():  # as ``not line.strip()`` (never ""), without a copy
                continue
            message = parse_message(line, self.path, self._line_number)
            if message.t < last_t:
                raise TourFormatError(
                    self.path,
                    self._line_number,
                    f"{message.type}: time {message.t} is before the previous message's {last_t}",
                )
            if (
                isinstance(message, ScanMessage)
                and message.laser is None
                and len(message.ranges) != beams
            ):
                raise TourFormatError(
                    self.path,
                    self._line_number,
                    f"scan: {len(message.ranges)} ranges, the header's laser has {beams} beams",
                )
            last_t = message.t
            if isinstance(message, UtteranceMessage) and message.audio is not None:
                message = self._spoken(message)
            yield message

    def _spoken(self, message: UtteranceMessage) -> UtteranceMessage:
        if self.header.version < AUDIO_VERSION:
            where = f"version {self.header.version}"
            reason = f"utterance: audio needs version {AUDIO_VERSION} (the header says {where})"
            raise TourFormatError(self.path, self._line_number, reason)
        if not self.transcribe:
            return message
        from core.errors import SemanticMapsError
        from core.speech.tour_clips import ClipTranscriber

        if self._clips is None:
            self._clips = ClipTranscriber(self.path.parent)
        try:
            return self._clips.transcribe(message)
        except SemanticMapsError as error:
            raise TourFormatError(self.path, self._line_number, f"utterance: {error}") from error

    def fraction_read(self) -> float:
        """How much of the file's bytes (compressed, if it is) were read so far, 0..1: a
        progress measure that needs no second pass to count the lines."""
        position = self._raw.tell() if not self._raw.closed else self._size
        return min(position / self._size, 1.0) if self._size else 1.0

    def close(self) -> None:
        self._file.close()
        self._raw.close()

    def __enter__(self) -> TourReader:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def encode_line(model: TourHeader | Message) -> str:
    """The canonical JSON text of one line (no newline)."""
    return model.model_dump_json()


class TourWriter:
    """Writes a tour file; gzip when the name ends in ``.gz``. Use as a context manager.

    Messages must come in non-decreasing time; a violation raises TourFormatError before
    anything wrong is written.
    """

    def __init__(self, path: str | Path, header: TourHeader) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._raw = self.path.open("wb")
        stream: gzip.GzipFile | io.BufferedWriter = self._raw
        if self.path.suffix == ".gz":
            stream = gzip.GzipFile(filename="", mode="wb", fileobj=self._raw, mtime=0)
        self._file = io.TextIOWrapper(stream, encoding="utf-8", newline="\n")
        self._last_t = float("-inf")
        self._count = 1
        self._file.write(encode_line(header) + "\n")

    def write(self, message: Message) -> None:
        if message.t < self._last_t:
            raise TourFormatError(
                self.path,
                self._count + 1,
                f"{message.type} at t={message.t}"
                f" would precede the previous message at t={self._last_t}",
            )
        self._file.write(encode_line(message) + "\n")
        self._last_t = message.t
        self._count += 1

    def write_all(self, messages: Iterable[Message]) -> None:
        for message in messages:
            self.write(message)

    def close(self) -> None:
        self._file.close()
        self._raw.close()

    def __enter__(self) -> TourWriter:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def write_tour(path: str | Path, header: TourHeader, messages: Iterable[Message]) -> None:
    """Write a whole tour from an iterable of messages (streamed, not collected)."""
    with TourWriter(path, header) as writer:
        writer.write_all(messages)

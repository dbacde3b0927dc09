"""Reading an uploaded tour within bounds, before its lines are parsed.

A gzip bomb is refused while it is being decompressed: the reader stops at the first of
``max_bytes`` decompressed, a line over ``max_line_bytes`` or more than ``max_lines`` lines,
holding one chunk at a time; ``count`` and ``find`` run in C, so a hundred megabytes of
blank lines take a fraction of a second, not a Python loop's minute.
"""

from __future__ import annotations

import gzip
import io
import zlib
from dataclasses import dataclass
from pathlib import Path

from app.settings import Settings
from core.errors import TourFormatError

CHUNK_BYTES = 2**20
GZIP_MAGIC = b"\x1f\x8b"


@dataclass(frozen=True)
class UploadBounds:
    """What an upload may hold once decompressed, and how long its lines may take to check
    (``timeout_s``); ``horizon_s``: the largest step of its clock between two messages."""

    max_bytes: int
    max_line_bytes: int
    max_lines: int
    timeout_s: float
    horizon_s: float

    @classmethod
    def of(cls, settings: Settings) -> UploadBounds:
        return cls(
            settings.max_tour_bytes,
            settings.max_line_bytes,
            settings.max_tour_lines,
            settings.validation_timeout_s,
            settings.max_time_jump_s,
        )


def _open(path: Path) -> io.BufferedIOBase:
    with path.open("rb") as probe:
        compressed = probe.read(2) == GZIP_MAGIC
    return gzip.open(path, "rb") if compressed else path.open("rb")


def check_bounds(path: Path, name: str, bounds: UploadBounds) -> int:
    """Decompress ``path`` once within ``bounds``; the number of lines.

    TourFormatError (named ``name``) on the first bound crossed or a corrupt gzip stream.
    """
    size = lines = open_line = 0  # open_line: bytes of the line not yet ended
    try:
        with _open(path) as file:
            while chunk := file.read(CHUNK_BYTES):
                size += len(chunk)
                if size > bounds.max_bytes:
                    raise TourFormatError(
                        name, None, f"more than {bounds.max_bytes} bytes once decompressed"
                    )
                longest, open_line = _longest(chunk, open_line)
                if longest > bounds.max_line_bytes:
                    raise TourFormatError(
                        name, None, f"a line is longer than {bounds.max_line_bytes} bytes"
                    )
                lines += chunk.count(b"\n")
                if lines > bounds.max_lines:
                    raise TourFormatError(name, None, f"more than {bounds.max_lines} lines")
    except (OSError, EOFError, zlib.error) as error:
        raise TourFormatError(name, None, f"unreadable ({error})") from None
    return lines + (open_line > 0)


def _longest(chunk: bytes, open_line: int) -> tuple[int, int]:
    """The longest line touched by ``chunk`` (bytes) and the length of the one left open."""
    first, last = chunk.find(b"\n"), chunk.rfind(b"\n")
    if first < 0:
        return open_line + len(chunk), open_line + len(chunk)
    inner = max(map(len, chunk[first + 1 : last].split(b"\n"))) if last > first else 0
    rest = len(chunk) - last - 1
    return max(open_line + first, inner, rest), rest

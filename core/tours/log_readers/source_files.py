"""Opening real robot logs, plain or gzip-compressed (told apart by the gzip magic bytes).

Every reader in this package streams its log, so a log is opened as a file object and read
front to back; nothing is loaded whole.
"""

from __future__ import annotations

import gzip
import io
from pathlib import Path
from typing import IO

from core.errors import TourFormatError

GZIP_MAGIC = b"\x1f\x8b"
# What open_binary returns: a log's bytes, decompressed or not.
BinaryFile = gzip.GzipFile | io.BufferedReader


def is_gzip(path: Path) -> bool:
    """True if the file starts with the gzip magic bytes."""
    with path.open("rb") as probe:
        return probe.read(2) == GZIP_MAGIC


def open_binary(path: str | Path) -> BinaryFile:
    """The log's bytes, decompressed if it is gzip; TourFormatError if it cannot be opened."""
    path = Path(path)
    try:
        if is_gzip(path):
            return gzip.open(path, "rb")
        return path.open("rb")
    except OSError as error:
        raise TourFormatError(path, None, f"cannot open: {error.strerror or error}") from error


def open_text(path: str | Path) -> IO[str]:
    """The log as text lines (ASCII in practice; undecodable bytes are replaced)."""
    return io.TextIOWrapper(open_binary(path), encoding="utf-8", errors="replace")


def log_stem(path: str | Path) -> str:
    """The file name without compression and log suffixes: ``aces.clf.gz`` -> ``aces``."""
    name = Path(path).name
    if name.endswith(".gz"):
        name = name[:-3]
    return name.rsplit(".", 1)[0] if "." in name else name


def log_suffix(path: str | Path) -> str:
    """The log's own suffix, ignoring ``.gz``: ``aces.clf.gz`` -> ``.clf``."""
    name = Path(path).name.lower()
    if name.endswith(".gz"):
        name = name[:-3]
    return Path(name).suffix

"""Where a session's messages come from: a sample tour, an uploaded tour file, or live input.

The server opens no path outside its tour folders: a sample tour is a bare name resolved
inside the sample tours folder (no separators, no ``..``); an upload is written by the
server itself into its sessions folder and read through completely, every line validated,
before any session starts from it.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import AsyncIterator, Callable, Generator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from app.session.errors import ProtocolError
from app.session.limits import check_header, check_message
from app.session.upload_bounds import UploadBounds, check_bounds
from core.errors import SemanticMapsError, TourFormatError, UnknownTourError
from core.tours.format import Message, TourHeader
from core.tours.io import TourReader
from core.tours.samples import TOUR_SUFFIX

SAMPLE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,127}")
UPLOAD_NAME = re.compile(r"[A-Za-z0-9._-]{1,128}")
SourceKind = Literal["sample", "upload", "live"]


class UploadError(SemanticMapsError):
    """An uploaded tour file is refused (too large, badly named)."""


class UploadTooLarge(UploadError):
    pass


@dataclass(frozen=True)
class TourSource:
    """A tour to map: its header and, unless live, the validated file holding its messages."""

    kind: SourceKind
    name: str
    header: TourHeader
    path: Path | None = None
    messages_total: int | None = None
    t_span: tuple[float, float] | None = None  # first and last message times (s)

    def messages(self) -> Generator[Message, None, None]:
        """The tour's messages from the start (nothing for live sessions); close() it to
        release the file early."""
        if self.path is None:
            return
        with TourReader(self.path) as reader:
            yield from reader


def sample_tour_path(name: str, tours_dir: Path) -> Path:
    """The file of a sample tour, resolved only inside ``tours_dir``; UnknownTourError if none."""
    known = sorted(p.name[: -len(TOUR_SUFFIX)] for p in tours_dir.glob(f"*{TOUR_SUFFIX}"))
    if not SAMPLE_NAME.fullmatch(name):
        raise UnknownTourError(
            f"{name!r} is not a sample tour name (letters, digits, _ and -; "
            f"sample tours: {', '.join(known) or 'none'})"
        )
    path = (tours_dir / f"{name}{TOUR_SUFFIX}").resolve()
    if path.parent != tours_dir.resolve() or not path.is_file():
        raise UnknownTourError(
            f"no sample tour named {name!r} (sample tours: {', '.join(known) or 'none'})"
        )
    return path


def _check(
    path: Path, bounds: UploadBounds | None = None
) -> tuple[TourHeader, int, tuple[float, float] | None]:
    """Read every line (JSON, fields, time order, beam counts, plausible values, and with
    ``bounds`` the clock's steps and the time taken): header, count, time span."""
    count, first, last = 0, 0.0, 0.0
    timeout_s = bounds.timeout_s if bounds else math.inf
    deadline = time.monotonic() + timeout_s
    with TourReader(path) as reader:
        _plausible(path, "header", check_header, reader.header)
        for message in reader:
            _plausible(path, f"message {count + 1}", check_message, message)
            if bounds and count and message.t - last > bounds.horizon_s:
                raise TourFormatError(
                    path,
                    None,
                    f"{message.type}: time {message.t} is {message.t - last:.6g} s "
                    f"after the previous message (more than {bounds.horizon_s:g} s)",
                )
            if count % 1000 == 0 and time.monotonic() > deadline:
                raise TourFormatError(path, None, f"checking took over {timeout_s:g} s")
            first = message.t if count == 0 else first
            count, last = count + 1, message.t
    if not count:
        raise TourFormatError(path, None, "the tour holds no message")
    return reader.header, count, (first, last)


def _plausible(path: Path, where: str, check: Callable[[Any], None], value: Any) -> None:
    try:
        check(value)
    except ProtocolError as error:
        raise TourFormatError(path, None, f"{where}: {error}") from None


def sample_source(name: str, tours_dir: Path) -> TourSource:
    """A sample tour by its bare name, every line validated."""
    path = sample_tour_path(name, tours_dir)
    header, count, span = _check(path)
    return TourSource("sample", name, header, path, count, span)


def upload_name(filename: str | None) -> str:
    """The name an upload is shown by: a plain file name, never a path."""
    name = filename or "upload.jsonl"
    if not UPLOAD_NAME.fullmatch(name) or name.startswith("."):
        raise UploadError(
            f"upload name {name!r} must be a plain file name (letters, digits, '.', '_' and '-')"
        )
    return name


async def save_upload(chunks: AsyncIterator[bytes], path: Path, max_bytes: int) -> Path:
    """Write an upload's bytes to ``path`` (in the sessions folder), at most ``max_bytes``."""
    size = 0
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with path.open("wb") as file:
            async for chunk in chunks:
                size += len(chunk)
                if size > max_bytes:
                    break
                file.write(chunk)
    except BaseException:  # the client went away mid-upload: keep nothing
        path.unlink(missing_ok=True)
        raise
    if size > max_bytes or size == 0:
        path.unlink(missing_ok=True)
        raise (
            UploadTooLarge(f"upload exceeds the limit of {max_bytes} bytes")
            if size
            else UploadError("the upload is empty: send the tour file as the request body")
        )
    return path


def upload_source(path: Path, name: str, bounds: UploadBounds | None = None) -> TourSource:
    """Validate a whole uploaded file (first its ``bounds``, if given); TourFormatError names
    the upload and the line."""
    if bounds is not None:
        check_bounds(path, name, bounds)
    try:
        header, count, span = _check(path, bounds)
    except TourFormatError as error:
        raise TourFormatError(name, error.location, error.reason) from None
    return TourSource("upload", name, header, path, count, span)


def local_source(name_or_path: str, tours_dir: Path) -> TourSource:
    """For the operator (``serve TOUR``), never a web request: a sample tour or a file path."""
    if SAMPLE_NAME.fullmatch(name_or_path):
        return sample_source(name_or_path, tours_dir)
    return upload_source(Path(name_or_path), Path(name_or_path).name)


def live_source(header: TourHeader) -> TourSource:
    """Live input described by ``header`` (the laser geometry, name, provenance)."""
    return TourSource("live", header.name, header)

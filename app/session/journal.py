"""A session's journal: an append-only file of everything its worker applied, in order.

One record per line, ``<crc32 hex> <json>``, each with a sequence number: first the
session's making (source, particles, seed, speed, play, baseline), then every input message
(stamped as applied), every control and every change of state, each with the message index
the worker had reached, so re-feeding the records reproduces the session exactly.

Fsync policy: every record is written and flushed to the operating system before the worker
applies it, so a killed server (``kill -9``) loses nothing it applied; records are fsync'd
to the disk when a control is journaled, when the journal closes, and otherwise at most
``fsync_s`` after a record (a power cut loses at most that much). A torn or corrupt last
record (a crash mid-write) is detected by its checksum or missing newline and dropped when
the journal is read; the file is cut back to the last good record before appending.
"""

from __future__ import annotations

import json
import logging
import os
import threading
import time
import zlib
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

JOURNAL_NAME = "journal.jsonl"


def _line(record: dict) -> bytes:
    text = json.dumps(record, separators=(",", ":"), allow_nan=False).encode()
    return b"%08x %s\n" % (zlib.crc32(text), text)


def read_records(path: Path) -> tuple[list[dict], int]:
    """The journal's good records, and the byte length they take (the rest is torn)."""
    records: list[dict] = []
    good = 0
    with path.open("rb") as file:
        for raw in file:
            crc, _, text = raw.rstrip(b"\n").partition(b" ")
            if not raw.endswith(b"\n") or crc != b"%08x" % zlib.crc32(text):
                log.warning("%s: dropping a torn record at byte %d", path, good)
                break
            try:
                records.append(json.loads(text))
            except ValueError:
                break
            good += len(raw)
    return records, good


class Journal:
    """Appends records to one session's journal file (any thread, one at a time)."""

    def __init__(self, path: Path, fsync_s: float = 1.0) -> None:
        self.path, self.fsync_s = path, fsync_s
        path.parent.mkdir(parents=True, exist_ok=True)
        records, good = read_records(path) if path.exists() else ([], 0)
        self._seq = records[-1]["seq"] + 1 if records else 0
        self._file = path.open("ab")
        self._file.truncate(good)  # a torn tail is cut off before anything follows it
        self._lock = threading.Lock()
        self._synced = time.monotonic()

    def append(self, kind: str, sync: bool = False, **fields: Any) -> int:
        """Write one record and flush it to the OS; fsync per the policy. Its sequence."""
        with self._lock:
            seq, self._seq = self._seq, self._seq + 1
            self._file.write(_line({"seq": seq, "kind": kind, **fields}))
            self._file.flush()
            now = time.monotonic()
            if sync or now - self._synced >= self.fsync_s:
                os.fsync(self._file.fileno())
                self._synced = now
        return seq

    def close(self) -> None:
        """Fsync and close (the file stays: the session is restored from it)."""
        with self._lock:
            if not self._file.closed:
                self._file.flush()
                os.fsync(self._file.fileno())
                self._file.close()


class NullJournal(Journal):
    """The journal of a session that is not kept (the server's default session)."""

    def __init__(self) -> None:
        pass

    def append(self, kind: str, sync: bool = False, **fields: Any) -> int:
        return -1

    def close(self) -> None:
        pass


NULL_JOURNAL = NullJournal()

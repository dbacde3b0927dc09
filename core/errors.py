"""The project's exceptions: one root, so callers catch one type."""

from __future__ import annotations

from pathlib import Path


class SemanticMapsError(Exception):
    """Root of every error the project raises on purpose."""


class TourFormatError(SemanticMapsError):
    """A tour file (or a real log being read) is malformed.

    The message names the file, the 1-based line (or byte offset for binary logs)
    and what is wrong, e.g. ``tour.jsonl:17: scan: ranges has 179 beams, header says 180``.
    """

    def __init__(
        self, path: str | Path | None, location: int | None, reason: str, unit: str = "line"
    ) -> None:
        self.path = str(path) if path is not None else "<stream>"
        self.location = location
        self.reason = reason
        self.unit = unit
        where = self.path if location is None else f"{self.path}:{location}"
        if unit != "line" and location is not None:
            where = f"{self.path}: {unit} {location}"
        super().__init__(f"{where}: {reason}")

    def __reduce__(self) -> tuple:
        """Rebuilt from its parts when unpickled (a replay's worker process sends it)."""
        return (type(self), (self.path, self.location, self.reason, self.unit))


class ConfigError(SemanticMapsError):
    """A configuration, recipe or world file is invalid."""


class UnknownTourError(SemanticMapsError):
    """A tour name is neither a sample tour nor an existing file."""

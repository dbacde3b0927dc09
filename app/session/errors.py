"""What a session refuses: the errors the API turns into 404, 409, 429 and 503."""

from __future__ import annotations

from core.errors import SemanticMapsError


class SessionNotFound(SemanticMapsError):
    """No session has that id (deleted, or never created)."""


class SessionConflict(SemanticMapsError):
    """The request does not fit the session (replay control on a live session, ...)."""


class SessionBusy(SemanticMapsError):
    """The session's command queue stayed full."""


class SessionLimit(SemanticMapsError):
    """The server already runs as many sessions as it may."""

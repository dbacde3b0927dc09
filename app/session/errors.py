"""What a session refuses: the errors the API turns into 403, 404, 409, 422, 429 and 503."""

from __future__ import annotations

from core.errors import SemanticMapsError


class ProtocolError(SemanticMapsError):
    """An input that cannot be taken: the reason goes back in an ``error`` event (or a 422)."""


class SessionNotFound(SemanticMapsError):
    """No session has that id (deleted, or never created)."""


class SessionForbidden(SemanticMapsError):
    """No role may do this to the session (delete the server's default session)."""


class SessionConflict(SemanticMapsError):
    """The request does not fit the session (replay control on a live session, ...)."""


class SessionBusy(SemanticMapsError):
    """The session's command queue stayed full."""


class SessionLimit(SemanticMapsError):
    """The server already runs as many sessions as it may."""

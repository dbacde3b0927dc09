"""The server's settings: one typed object read from ``SEMANTIC_MAPS_*`` environment variables.

Read once at the edge (``create_app``, ``app.cli.serve``) and handed down. The sample tours
folder is not a field: ``tours_dir()`` asks ``core.tours.samples``, the one reader of
``SEMANTIC_MAPS_TOURS``. With no tokens set the server is the local demo: everyone may send
input and control. When either token is set, every request needs one (``Authorization:
Bearer``, a websocket's ``semantic-maps.token.<token>`` subprotocol, or ``?token=``): the
guide token may send input and control, the reviewer token only reads. A browser request
from another origin (``Origin`` neither the ``Host`` nor in ``allowed_origins``) is
refused whatever its token (``app.server.origins``).
"""

from __future__ import annotations

import hmac
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

Role = Literal["guide", "reviewer"]
APP_SUBPROTOCOL = "semantic-maps"  # what a websocket offering a token is accepted with
TOKEN_SUBPROTOCOL = "semantic-maps.token."  # + the token: a websocket subprotocol


class Settings(BaseSettings):
    """Server settings; every field can be set as ``SEMANTIC_MAPS_<NAME>``."""

    model_config = SettingsConfigDict(env_prefix="SEMANTIC_MAPS_", extra="ignore", frozen=True)

    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    viser_port: int = Field(default=8080, ge=0, le=65535)
    guide_token: str | None = None
    reviewer_token: str | None = None
    data_dir: Path | None = Field(
        default=None,
        description=(
            "where sessions live across restarts: their journals and uploaded tours; None:"
            " sessions_dir if set, else $XDG_DATA_HOME/semantic-maps (~/.local/share/...)"
        ),
    )
    sessions_dir: Path | None = Field(
        default=None, description="the data folder's older name, used when data_dir is unset"
    )
    journal_fsync_s: float = Field(
        default=1.0,
        ge=0.0,
        description=(
            "journals are flushed to the OS after every record (a killed server loses nothing)"
            " and fsync'd at most this long after a record, and on every control (0: always)"
        ),
    )
    max_upload_bytes: int = Field(default=256 * 2**20, gt=0)
    max_tour_bytes: int = Field(
        default=2 * 2**30, gt=0, description="largest upload once decompressed"
    )
    max_tour_lines: int = Field(default=5_000_000, gt=0, description="lines in an upload")
    max_line_bytes: int = Field(default=4 * 2**20, gt=0, description="longest line of an upload")
    validation_timeout_s: float = Field(
        default=120.0, gt=0.0, description="time to check an upload's every line"
    )
    max_time_jump_s: float = Field(
        default=3600.0,
        gt=0.0,
        description="largest step of a session's clock from one message to the next",
    )
    finished_ttl_s: float = Field(
        default=3600.0,
        gt=0.0,
        description=(
            "finished and failed sessions are deleted this long after their last command,"
            " and sooner when a new session needs their slot"
        ),
    )
    idle_ttl_s: float = Field(
        default=7 * 86400.0, gt=0.0, description="any other session idle this long is deleted"
    )
    max_message_bytes: int = Field(
        default=2**20,
        gt=0,
        description=("largest websocket input message; a 360-beam scan is about 8 kB"),
    )
    queue_size: int = Field(default=1024, gt=0, description="commands waiting per session")
    max_sessions: int = Field(default=16, gt=0)
    particles: int = Field(default=10, ge=1)
    seed: int = 0
    snapshot_interval_s: float = Field(
        default=1.0,
        ge=0.0,
        description=(
            "while playing, publish a fresh snapshot at most this often (always when idle)"
        ),
    )
    command_timeout_s: float = Field(default=120.0, gt=0.0)
    reap_every_s: float = Field(
        default=60.0, gt=0.0, description="how often expired sessions are looked for"
    )
    allowed_origins: list[str] = Field(
        default=[],
        description=(
            "browser origins besides the server's own (scheme://host[:port]) that may call"
            " the API; JSON list in the environment"
        ),
    )

    def data_folder(self) -> Path:
        """Where journals and uploads are kept (see ``data_dir``)."""
        if self.data_dir is not None or self.sessions_dir is not None:
            return Path(self.data_dir or self.sessions_dir or ".")
        base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
        return Path(base) / "semantic-maps"

    @property
    def auth_enabled(self) -> bool:
        return self.guide_token is not None or self.reviewer_token is not None

    def role_of(self, token: str | None) -> Role | None:
        """The role a token grants; every caller is a guide when no token is configured."""
        if not self.auth_enabled:
            return "guide"
        granted: tuple[tuple[Role, str | None], ...] = (
            ("guide", self.guide_token),
            ("reviewer", self.reviewer_token),
        )
        for role, expected in granted:
            if (
                token is not None
                and expected is not None
                and hmac.compare_digest(token.encode(), expected.encode())
            ):
                return role
        return None

    def denial(self, token: str | None, need: Role) -> tuple[int, str] | None:
        """None when the token may do what ``need`` allows, else (HTTP status, reason)."""
        role = self.role_of(token)
        if role is None:
            return 401, (
                "a token is required: Authorization: Bearer, a websocket subprotocol "
                "semantic-maps.token.<token>, or ?token="
                if token is None
                else "the token is not valid"
            )
        if need == "guide" and role != "guide":
            return 403, "the reviewer token may only read; this needs the guide token"
        return None

    @staticmethod
    def token_from(headers: Mapping[str, str], query: Mapping[str, str]) -> str | None:
        """The bearer token of a request: ``Authorization: Bearer`` first, then a websocket
        subprotocol ``semantic-maps.token.<token>``, else ``?token=``."""
        header = headers.get("authorization", "")
        if header.lower().startswith("bearer "):
            return header[7:].strip()
        for offered in subprotocols(headers):
            if offered.startswith(TOKEN_SUBPROTOCOL):
                return offered[len(TOKEN_SUBPROTOCOL) :]
        return query.get("token")

    @staticmethod
    def tours_dir() -> Path:
        """The sample tours folder this server may open tours from.

        ``core.tours.samples`` is its one reader: ``$SEMANTIC_MAPS_TOURS``, else the
        checkout's or the installed ``sample_tours``.
        """
        from core.tours.samples import sample_tours_dir

        return sample_tours_dir().resolve()


def subprotocols(headers: Mapping[str, str]) -> list[str]:
    """The websocket subprotocols a handshake offers (``Sec-WebSocket-Protocol``)."""
    offered = headers.get("sec-websocket-protocol", "")
    return [p.strip() for p in offered.split(",") if p.strip()]


def chosen_subprotocol(headers: Mapping[str, str]) -> str | None:
    """The subprotocol to accept a websocket with: ``semantic-maps`` when offered (beside a
    token), else a token subprotocol offered alone (a client must get one it offered)."""
    offered = subprotocols(headers)
    if APP_SUBPROTOCOL in offered:
        return APP_SUBPROTOCOL
    return next((p for p in offered if p.startswith(TOKEN_SUBPROTOCOL)), None)

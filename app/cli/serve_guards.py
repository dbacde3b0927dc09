"""What ``serve`` checks before it starts: an exposed address needs tokens (or
``--insecure-demo``), TLS needs both files, and ``--token-file`` holds (or makes) them."""

from __future__ import annotations

import ipaddress
import json
import os
import secrets
from pathlib import Path
from typing import TYPE_CHECKING

from core.errors import SemanticMapsError

if TYPE_CHECKING:
    from app.settings import Settings


def is_loopback(host: str) -> bool:
    """Whether ``host`` only listens on this machine (localhost, 127.0.0.0/8, ::1)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def exposure_refusal(settings: Settings, insecure_demo: bool) -> str | None:
    """Why ``serve`` will not start with these settings (None: it may)."""
    if settings.auth_enabled or is_loopback(settings.host) or insecure_demo:
        return None
    return (
        f"--host {settings.host} reaches other machines and no tokens are set: set "
        "SEMANTIC_MAPS_GUIDE_TOKEN / SEMANTIC_MAPS_REVIEWER_TOKEN, pass --token-file, or "
        "accept an open demo with --insecure-demo"
    )


def tls_refusal(certfile: Path | None, keyfile: Path | None) -> str | None:
    """Why these TLS files will not do (None: they may, or neither is given)."""
    if (certfile is None) != (keyfile is None):
        return "give both --ssl-certfile and --ssl-keyfile (or neither)"
    for flag, path in (("--ssl-certfile", certfile), ("--ssl-keyfile", keyfile)):
        if path is not None and not path.is_file():
            return f"{flag} {path}: no such file"
    return None


def tokens_from_file(path: Path) -> dict[str, str]:
    """The guide and reviewer tokens kept in ``path`` (JSON); made and printed once when the
    file does not exist yet (written readable by its owner only)."""
    if path.exists():
        data = json.loads(path.read_text())
        tokens = {f"{role}_token": data.get(role) for role in ("guide", "reviewer")}
        if not all(isinstance(t, str) and len(t) >= 16 for t in tokens.values()):
            raise SemanticMapsError(f"{path}: needs a 'guide' and a 'reviewer' token")
        print(f"tokens: read from {path}")
        return tokens
    made = {role: secrets.token_urlsafe(24) for role in ("guide", "reviewer")}
    path.parent.mkdir(parents=True, exist_ok=True)
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(descriptor, "w") as out:
        json.dump(made, out)
    print(f"tokens generated into {path} (shown once):")
    print(f"  guide token:    {made['guide']}")
    print(f"  reviewer token: {made['reviewer']}")
    return {f"{role}_token": token for role, token in made.items()}

"""Who a viewer client is: the same tokens as the API, and where its page came from.

With tokens configured a browser proves a role with the API's token: carried in the
``semantic_maps_token`` cookie (``GET /viewer?token=`` on the API sets it; cookies are per
host, not per port, so the viser websocket handshake carries it) or typed into the viewer's
sign-in box. Until then it is signed out: no map and no control exist for it. A handshake
whose ``Origin`` names another host than the one it connected to never gets a role, with or
without tokens, so a page elsewhere cannot drive a local demo through a visitor's browser.
Only host names are compared (not ports), so a mapped Docker port or a reverse proxy that
keeps the Host header still works.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from http.cookies import CookieError, SimpleCookie
from typing import Literal
from urllib.parse import urlsplit

import viser

Role = Literal["guide", "reviewer"]
COOKIE = "semantic_maps_token"


@dataclass(frozen=True)
class Handshake:
    """What a client's websocket handshake said: its Origin, Host and token cookie."""

    origin: str | None = None
    host: str | None = None
    cookie_token: str | None = None


def handshake_of(server: viser.ViserServer, client: viser.ClientHandle) -> Handshake:
    """The handshake headers of ``client``'s websocket.

    viser keeps the websockets connection (with its request) but exposes no accessor; this
    is the one place that reads it. Without it every field is None: no cookie, no Origin.
    """
    websock = getattr(server, "_websock_server", None)
    connection = getattr(websock, "_live_connections", {}).get(client.client_id)
    request = getattr(connection, "request", None)
    headers = getattr(request, "headers", None)
    return handshake_from_headers(headers) if headers is not None else Handshake()


def handshake_from_headers(headers: Mapping[str, str]) -> Handshake:
    """A ``Handshake`` from request headers (case-insensitive mapping)."""
    return Handshake(headers.get("Origin"), headers.get("Host"), _cookie(headers.get("Cookie")))


def _cookie(header: str | None) -> str | None:
    if not header:
        return None
    try:
        morsel = SimpleCookie(header).get(COOKIE)
    except CookieError:
        return None
    return morsel.value if morsel is not None and morsel.value else None


def same_site(handshake: Handshake) -> bool:
    """True unless the handshake names an Origin whose host is not the host it connected to.

    No Origin at all is a non-browser client (it may hold a token; a browser page on another
    site cannot hide its Origin).
    """
    if handshake.origin is None:
        return True
    origin = urlsplit(handshake.origin)
    host = urlsplit(f"//{handshake.host or ''}")
    return (
        origin.scheme in ("http", "https")
        and origin.hostname is not None
        and origin.hostname == host.hostname
    )


def api_base_of(handshake: Handshake, scheme: str, port: int | None) -> str | None:
    """The API's address as this browser reaches it: the host it connected to (its Host
    header, so a Docker port mapping or a LAN name still works), on the API's ``port``."""
    if port is None or not handshake.host:
        return None
    hostname = urlsplit(f"//{handshake.host}").hostname
    if not hostname:
        return None
    hostname = f"[{hostname}]" if ":" in hostname else hostname
    return f"{scheme}://{hostname}:{port}"


@dataclass(frozen=True)
class Access:
    """The viewer's door: the API's ``role_of(token)``, whether tokens are set, whether the
    Origin is checked (``serve`` does; tests of the panels may not)."""

    role_of: Callable[[str | None], Role | None] = lambda _token: "guide"
    auth_enabled: bool = False
    check_origin: bool = True

    def first_role(self, handshake: Handshake) -> Role | None:
        """The role a client has on connecting: the cookie's, or everyone's without tokens."""
        if not self.trusted(handshake):
            return None
        if not self.auth_enabled:
            return "guide"
        return self.role_of(handshake.cookie_token) if handshake.cookie_token else None

    def trusted(self, handshake: Handshake) -> bool:
        """Whether the client's page is ours (see ``same_site``)."""
        return not self.check_origin or same_site(handshake)

    def sign_in(self, handshake: Handshake, token: str) -> Role | None:
        """The role ``token`` grants this client (None: refused)."""
        token = token.strip()
        if not token or not self.trusted(handshake):
            return None
        return self.role_of(token)

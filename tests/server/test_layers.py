"""The server never imports the viewer: only ``app.cli.serve`` joins the two."""

from __future__ import annotations

import subprocess
import sys

SERVER_MODULES = (
    "app.server.factory",
    "app.server.auth",
    "app.server.worker",
    "app.server.exports",
    "app.server.routers.sessions",
    "app.server.routers.replay",
    "app.server.routers.maps",
    "app.server.routers.sockets",
)


def test_the_server_imports_neither_frontend_nor_viser() -> None:
    code = (
        f"import sys\nfor name in {SERVER_MODULES!r}:\n    __import__(name)\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('frontend', 'viser')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"

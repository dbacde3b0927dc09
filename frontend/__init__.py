"""Viser viewer for guides and reviewers; imports ``core`` and ``app.session``, never the server.

``start_viewer(port, callbacks)`` starts a viser server with the map scene and panels and
returns the ``ViewerSink`` a server publishes snapshots to.
"""

from __future__ import annotations

from frontend.callbacks import ViewerCallbacks
from frontend.sink import ViewerSink

__all__ = ["ViewerCallbacks", "ViewerSink", "start_viewer"]


def start_viewer(
    port: int,
    callbacks: ViewerCallbacks | None = None,
    host: str = "0.0.0.0",
    max_rate_hz: float = 5.0,
) -> ViewerSink:
    """A viser server on ``port`` showing whatever is published to the returned sink."""
    import viser

    server = viser.ViserServer(host=host, port=port, label="semantic maps")
    server.gui.configure_theme(control_width="large")
    return ViewerSink(server, callbacks, max_rate_hz)

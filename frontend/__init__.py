"""Viser viewer for guides and reviewers; imports ``core`` and ``app.session``, never the server.

``start_viewer(port, callbacks, access=...)`` starts a viser server whose every browser gets
its own view (``frontend.client_view``) and returns the ``ViewerSink`` a server publishes
snapshots to.
"""

from __future__ import annotations

from frontend.access import Access
from frontend.callbacks import ViewerCallbacks
from frontend.sink import ViewerSink

__all__ = ["Access", "ViewerCallbacks", "ViewerSink", "start_viewer"]


def start_viewer(
    port: int,
    callbacks: ViewerCallbacks | None = None,
    host: str = "127.0.0.1",
    max_rate_hz: float = 5.0,
    access: Access | None = None,
) -> ViewerSink:
    """A viser server on ``host:port`` showing whatever is published to the returned sink."""
    import viser

    server = viser.ViserServer(host=host, port=port, label="semantic maps", verbose=False)
    server.gui.configure_theme(control_width="large", show_share_button=False)
    return ViewerSink(server, callbacks, max_rate_hz, access)

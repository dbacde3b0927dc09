"""A raw viser websocket client: what a script (not a browser) can send the viewer port.

It speaks viser's wire format directly: server frames are zstd-compressed msgpack (a
16-byte header of sizes, then the payload), client messages plain msgpack dicts with a
``type``. It records the GUI elements the server created for it, so a test can send a
hostile value to every control it was given.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import msgspec
import viser
import zstandard
from websockets.sync.client import ClientConnection, connect

GUI_TYPES_WITH_VALUES = (
    "GuiTextMessage",
    "GuiSliderMessage",
    "GuiDropdownMessage",
    "GuiCheckboxMessage",
    "GuiButtonGroupMessage",
    "GuiButtonMessage",
)


@dataclass
class RawViser:
    """One connection; ``elements`` maps GUI uuid -> (message type, label)."""

    socket: ClientConnection
    elements: dict[str, tuple[str, str]] = field(default_factory=dict)
    forms: set[str] = field(default_factory=set)

    def pump(self, seconds: float) -> None:
        """Read what the server sends for ``seconds``, noting GUI elements."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                frame = self.socket.recv(timeout=left)
            except TimeoutError:
                return
            if isinstance(frame, bytes):
                self._note(frame)

    def _note(self, frame: bytes) -> None:
        inner_size = int.from_bytes(frame[:8], "little")
        compressed_size = int.from_bytes(frame[8:16], "little")
        inner = zstandard.ZstdDecompressor().decompress(
            frame[16 : 16 + compressed_size], max_output_size=inner_size
        )
        for message in msgspec.msgpack.decode(inner).get("messages", ()):
            kind = message.get("type", "")
            if kind == "GuiFormMessage":
                self.forms.add(message["uuid"])
            elif kind.startswith("Gui") and "uuid" in message and "props" in message:
                label = str(message["props"].get("label", ""))
                self.elements[message["uuid"]] = (kind, label)

    def labels(self) -> set[str]:
        return {label for _, label in self.elements.values()}

    def send(self, message: dict) -> None:
        self.socket.send(msgspec.msgpack.encode(message))

    def set_value(self, uuid: str, value: object) -> None:
        self.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})

    def uuid_of(self, label: str) -> str | None:
        return next((u for u, (_, text) in self.elements.items() if text == label), None)

    def attack_everything(self, text: str) -> None:
        """Every element it was given gets a hostile value; every form is submitted."""
        for uuid, (kind, _label) in self.elements.items():
            if kind == "GuiSliderMessage":
                self.set_value(uuid, 1e-300)
            elif kind == "GuiTextMessage":
                self.set_value(uuid, text)
            elif kind in ("GuiButtonMessage", "GuiButtonGroupMessage"):
                self.set_value(uuid, "Pause" if kind == "GuiButtonGroupMessage" else True)
        for form in self.forms:
            self.send({"type": "GuiFormSubmitMessage", "uuid": form})


def open_raw(url: str, headers: dict[str, str] | None = None) -> RawViser:
    """Connect to a viser port as its own client does (the version subprotocol)."""
    socket = connect(
        url.replace("http://", "ws://", 1),
        subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
        additional_headers=headers or {},
        max_size=None,
        open_timeout=10,
    )
    raw = RawViser(socket)
    # viser counts a client as connected (and builds its GUI) at its first camera report.
    raw.send(
        {
            "type": "ViewerCameraMessage",
            "wxyz": (1.0, 0.0, 0.0, 0.0),
            "position": (0.0, 0.0, 10.0),
            "fov": 1.3,
            "near": 0.01,
            "far": 1000.0,
            "image_height": 800,
            "image_width": 1280,
            "look_at": (0.0, 0.0, 0.0),
            "up_direction": (0.0, 0.0, 1.0),
        }
    )
    return raw

"""The sign-in box of a viewer whose server has tokens: who this browser is, and a token field.

Shown to every browser when tokens are configured (and to a page of a foreign site, which
only reads why it gets nothing). ``on_token(text)`` gets what was typed; the owner checks
it against the API's tokens and rebuilds the browser's panels for the role it grants.
"""

from __future__ import annotations

import html
from collections.abc import Callable

import viser

from frontend.access import Role
from frontend.panels import PAD

ROLE_TEXT = {
    "guide": "Signed in as <b>guide</b>: you may speak and control the replay.",
    "reviewer": "Signed in as <b>reviewer</b>: you may look, not speak or control.",
    None: "Signed out: enter the guide or reviewer token to see the map.",
}
FOREIGN = (
    "This page was opened from another site than this server's: the viewer shows nothing "
    "and takes no input from it. Open the viewer's own address."
)


class SignInPanel:
    """The role line, and (unless the page is foreign) a token field that submits on Enter."""

    def __init__(
        self,
        gui: viser.GuiApi,
        role: Role | None,
        trusted: bool,
        on_token: Callable[[str], None],
        message: str = "",
    ) -> None:
        text = ROLE_TEXT[role] if trusted else FOREIGN
        if message:
            text += f"<br><span style='color:#d62728'>{html.escape(message)}</span>"
        self.status = gui.add_html(f"<div style='font-size:0.85em;{PAD}'>{text}</div>")
        self.token: viser.GuiTextHandle | None = None
        if not trusted:
            return
        with gui.add_form(None) as form:
            self.token = gui.add_text("Token", initial_value="", hint="the guide or reviewer token")
            sign_in = gui.add_button("Sign in")
        sign_in.on_click(lambda _event: self._submit(on_token))
        form.on_submit(lambda event: event.client is not None and self._submit(on_token))

    def _submit(self, on_token: Callable[[str], None]) -> None:
        assert self.token is not None
        typed, self.token.value = self.token.value, ""
        if typed.strip():
            on_token(typed)

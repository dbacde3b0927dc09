"""Speech fixtures: one recognizer for the module (building it loads the models), and
clips spoken by espeak-ng. Without espeak-ng and sox the synthesized tests are skipped
with the reason; CI installs both."""

from __future__ import annotations

import pytest

from core.speech.recognizer import Recognizer
from core.speech.synthesis import available

SYNTHESIS_MISSING = available()
needs_synthesis = pytest.mark.skipif(
    SYNTHESIS_MISSING is not None, reason=f"speech synthesis: {SYNTHESIS_MISSING}"
)


@pytest.fixture(scope="session")
def recognizer() -> Recognizer:
    return Recognizer(["copy room", "loading dock", "server room", "student lounge", "printer"])

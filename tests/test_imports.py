"""House rule 1: imports flow one way; ``core`` never pulls in the web stack."""

from __future__ import annotations

import subprocess
import sys

import pytest

CORE_MODULES = [
    "core",
    "core.tours.format",
    "core.tours.io",
    "core.tours.summary",
    "core.tours.recipes",
    "core.tours.samples",
    "core.errors",
    "core.tours.revisits",
    "core.tours.log_readers",
    "core.tours.simulation.simulator",
    "core.mapping.pose_graph",
    "core.mapping.labels",
]


@pytest.mark.parametrize("module", CORE_MODULES)
def test_core_imports_without_web_stack(module: str) -> None:
    code = (
        "import sys\n"
        "for name in ('fastapi', 'uvicorn', 'viser', 'app', 'frontend'):\n"
        "    sys.modules[name] = None  # any import of these now raises ImportError\n"
        f"import {module}\n"
        "loaded = sorted(m for m in ('fastapi', 'uvicorn', 'viser', 'starlette') "
        "if sys.modules.get(m) is not None)\n"
        "print(','.join(loaded))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == ""


def test_cli_import_is_light() -> None:
    code = "import sys, app.cli.main; print('gtsam' in sys.modules, 'cv2' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.stdout.split() == ["False", "False"], result.stderr

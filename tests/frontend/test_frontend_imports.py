import subprocess
import sys


def test_frontend_imports_core_but_never_app():
    code = (
        "import sys, frontend, frontend.sink, frontend.scene, frontend.panels; "
        "print(sorted(m for m in sys.modules if m == 'app' or m.startswith('app.')))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "[]"

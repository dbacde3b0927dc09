import subprocess
import sys


def test_frontend_imports_the_session_layer_but_never_the_server():
    code = (
        "import sys, frontend, frontend.sink, frontend.scene, frontend.panels; "
        "print(sorted(m for m in sys.modules if m.startswith(('app.server', 'app.cli', "
        "'fastapi', 'uvicorn', 'starlette'))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "[]"

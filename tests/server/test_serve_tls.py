"""``serve --ssl-certfile/--ssl-keyfile``: a real server answers over HTTPS (the guide's
microphone page needs a secure context off localhost), and half a pair is refused."""

from __future__ import annotations

import os
import shutil
import ssl
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from websockets.sync.client import connect

from app.cli.serve import tls_refusal
from tests.server.test_restart import free_port

SERVE = [sys.executable, "-m", "app.cli.main", "serve"]
ROOT = Path(__file__).resolve().parents[2]


def _certificate(folder: Path) -> tuple[Path, Path]:
    cert, key = folder / "cert.pem", folder / "key.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1"]
        + [
            "-subj",
            "/CN=127.0.0.1",
            "-addext",
            "subjectAltName=IP:127.0.0.1",
            "-keyout",
            str(key),
            "-out",
            str(cert),
        ],
        check=True,
        capture_output=True,
    )
    return cert, key


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl for a certificate")
def test_serve_over_https_serves_the_guide_page_and_its_sockets(tmp_path: Path) -> None:
    cert, key = _certificate(tmp_path)
    port, viser_port = free_port(), free_port()
    env = {**os.environ, "SEMANTIC_MAPS_DATA_DIR": str(tmp_path / "data")}
    env["SEMANTIC_MAPS_PARTICLES"] = "2"
    log = tmp_path / "serve.log"
    command = [*SERVE, "--port", str(port), "--viser-port", str(viser_port)]
    tls = ["--ssl-certfile", str(cert), "--ssl-keyfile", str(key)]
    process = subprocess.Popen(
        command + tls, env=env, stdout=log.open("wb"), stderr=subprocess.STDOUT, cwd=ROOT
    )
    try:
        trusted = ssl.create_default_context(cafile=str(cert))
        with httpx.Client(base_url=f"https://127.0.0.1:{port}", verify=trusted) as http:
            for _ in range(600):
                try:
                    sessions = http.get("/api/sessions")
                    break
                except httpx.TransportError:
                    time.sleep(0.1)
            else:
                raise AssertionError(f"no HTTPS server: {log.read_text()[-2000:]}")
            assert sessions.status_code == 200
            page = http.get("/guide")
            assert page.status_code == 200 and "Hold to talk" in page.text
            sid = sessions.json()[0]["id"]
        url = f"wss://127.0.0.1:{port}/ws/sessions/{sid}/speech"
        with connect(url, ssl=trusted) as speech:
            speech.send('{"type": "stop"}')
            assert "'stop' without 'start'" in speech.recv(timeout=30)
        assert f"API: https://127.0.0.1:{port}/docs" in log.read_text()
        with pytest.raises(httpx.TransportError):  # plain HTTP is not served any more
            httpx.get(f"http://127.0.0.1:{port}/api/sessions", timeout=5)
    finally:
        process.terminate()
        process.wait(30)


def test_half_a_certificate_pair_or_a_missing_file_is_refused(tmp_path: Path) -> None:
    assert tls_refusal(None, None) is None
    assert "both --ssl-certfile and --ssl-keyfile" in str(tls_refusal(tmp_path / "c", None))
    missing = tls_refusal(tmp_path / "cert.pem", tmp_path / "key.pem")
    assert missing == f"--ssl-certfile {tmp_path / 'cert.pem'}: no such file"
    result = subprocess.run(
        [*SERVE, "--ssl-keyfile", str(tmp_path / "key.pem")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert result.returncode == 2
    assert "give both --ssl-certfile and --ssl-keyfile" in result.stdout

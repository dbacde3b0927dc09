"""The built wheel is the product: installed outside the checkout, with no editable install,
it finds its data (grounding weights, sample tours) and maps a tour in semantic mode."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

from core.tours.io import TourReader, TourWriter

ROOT = Path(__file__).resolve().parents[1]
PREFIX_MESSAGES = 2500  # about the first minute of stata_floor1: the lobby and the hallway


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out), str(ROOT)],
        check=True,
        capture_output=True,
    )
    [built] = out.glob("semantic_maps-*.whl")
    return built


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh virtual environment holding the wheel; its dependencies are read from this
    interpreter's site-packages through a .pth line, which (unlike a site folder) does not
    run that folder's own .pth files, so this checkout's editable install stays out."""
    env = tmp_path_factory.mktemp("installed") / "venv"
    venv.EnvBuilder(with_pip=False).create(env)
    python = env / "bin" / "python"
    site = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    (Path(site) / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    pip = [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps"]
    subprocess.run([*pip, str(wheel)], check=True, capture_output=True)
    return python


def run_installed(python: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SEMANTIC_MAPS_", "PYTHON"))}
    return subprocess.run(
        [str(python), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )


def test_the_wheel_carries_every_shipped_data_file(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "core/language/training/grounding_weights.json" in names
    tracked = subprocess.run(
        ["git", "ls-files", "sample_tours"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.splitlines()
    data = {n.split(".data/data/share/semantic-maps/", 1)[-1] for n in names if ".data/" in n}
    assert tracked and set(tracked) <= data


def test_installed_wheel_maps_a_tour_prefix_in_semantic_mode(
    installed: Path, tmp_path: Path
) -> None:
    prefix = tmp_path / "stata_prefix.jsonl.gz"
    with TourReader(ROOT / "sample_tours" / "stata_floor1.jsonl.gz") as reader:
        with TourWriter(prefix, reader.header) as writer:
            for k, message in enumerate(reader):
                if k == PREFIX_MESSAGES:
                    break
                writer.write(message)
    where = run_installed(installed, tmp_path, "-c", "import core; print(core.__file__)")
    assert where.stdout.startswith(str(installed.parent.parent)), where.stderr
    out = tmp_path / "result.json"
    replay = run_installed(
        installed, tmp_path, "-m", "app.cli.main", "replay", str(prefix),
        "--particles", "3", "--out", str(out),
    )  # fmt: skip
    assert replay.returncode == 0, replay.stderr
    result = json.loads(out.read_text())
    assert result["mode"] == "semantic"
    assert result["snapshot"]["node_count"] > 10
    assert "elevator lobby" in result["snapshot"]["vocabulary"]


def test_installed_wheel_finds_its_sample_tours(installed: Path, tmp_path: Path) -> None:
    listed = run_installed(installed, tmp_path, "-m", "app.cli.main", "tour", "list")
    assert listed.returncode == 0, listed.stderr
    assert "share/semantic-maps/sample_tours" in listed.stdout
    assert "stata_floor1" in listed.stdout and "not generated" not in listed.stdout

"""The examples in docs/examples run as a newcomer would run them, and do what they say."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def run_example(name: str, *args: str, cwd: Path) -> str:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_replay_and_plot_writes_the_map_and_the_metrics(tmp_path: Path) -> None:
    out = run_example("replay_and_plot.py", "stata_floor1", "--particles", "3", cwd=tmp_path)
    lines = dict(line.split(": ", 1) for line in out.splitlines() if ": " in line)
    assert float(lines["topology_mass"]) >= 0.0 and float(lines["ate_rmse_m"]) < 5.0
    image = cv2.imread(str(tmp_path / "map.png"))
    assert image is not None and image.shape[0] > 500 and image.shape[1] > 500


def test_parse_and_ground_applies_the_description_after_its_landmark(tmp_path: Path) -> None:
    out = run_example("parse_and_ground.py", "The gym is down the hallway", cwd=tmp_path)
    assert "'relation': 'down', 'landmark': 'hallway'" in out
    assert "queued" in out and "grounded in" in out
    assert out.count("gym: node") == 3


def test_parse_and_ground_says_when_it_cannot_read_the_words(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "parse_and_ground.py"), "turn left twice"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 1 and "'understood': False" in done.stdout

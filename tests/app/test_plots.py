"""Map plots: a real (short) replay renders to a non-blank PNG of the expected size, and the
true path is moved into the estimate's frame."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from app.plots import (
    DPI,
    FIGURE_SIZE_IN,
    label_colours,
    plot_map,
    plot_side_by_side,
    true_path_in_estimate,
)
from core.config import EngineConfig
from core.evaluation.metrics import rigid_alignment
from core.evaluation.replay import ReplayResult, replay

MESSAGES = 1300  # past the first two utterances: two labels in the vocabulary


@pytest.fixture(scope="module")
def short_tour(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The header and first messages of the Stata floor 1 sample tour (a few nodes)."""
    source = Path(__file__).resolve().parents[2] / "sample_tours" / "stata_floor1.jsonl.gz"
    with gzip.open(source, "rt") as lines:
        head = [line for _, line in zip(range(MESSAGES + 1), lines)]
    path = tmp_path_factory.mktemp("tours") / "stata_head.jsonl"
    path.write_text("".join(head))
    return path


@pytest.fixture(scope="module")
def results(short_tour: Path) -> dict[str, ReplayResult]:
    config = EngineConfig(particles=2)
    return {
        "semantic": replay(short_tour, config),
        "baseline": replay(short_tour, config.for_baseline()),
    }


def _read_png(path: Path) -> np.ndarray:
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert image is not None
    return image


def _pixels_of(image: np.ndarray, colour: str) -> int:
    from matplotlib.colors import to_rgb

    bgr = np.round(np.array(to_rgb(colour))[::-1] * 255)
    return int(np.all(np.abs(image.astype(float) - bgr) <= 2, axis=2).sum())


def _distinct_colours(image: np.ndarray) -> int:
    return len(np.unique(image.reshape(-1, 3), axis=0))


def test_short_replay_has_nodes_and_truth(results: dict[str, ReplayResult]) -> None:
    result = results["semantic"]
    assert len(result.snapshot.top.nodes) >= 3
    assert result.truth.has_poses
    assert len(result.snapshot.vocabulary) >= 2
    assert any(result.snapshot.top.most_likely_labels())


def test_plot_map_writes_a_non_blank_png(results: dict[str, ReplayResult], tmp_path: Path) -> None:
    path = plot_map(results["semantic"], tmp_path / "map.png")
    image = _read_png(path)
    side = round(FIGURE_SIZE_IN * DPI)
    assert image.shape == (side, side, 3)
    assert image.var() > 100
    assert _distinct_colours(image) >= 8
    # The labelled nodes' colours appear, and the unknown-space grey of the grid.
    for colour in label_colours(results["semantic"].snapshot.vocabulary).values():
        assert _pixels_of(image, colour) > 20, colour
    assert np.all(np.abs(image.astype(int) - 216) <= 1, axis=2).sum() > 1000


def test_side_by_side_is_two_panels_wide(results: dict[str, ReplayResult], tmp_path: Path) -> None:
    path = plot_side_by_side(results["baseline"], results["semantic"], tmp_path / "side.png")
    image = _read_png(path)
    side = round(FIGURE_SIZE_IN * DPI)
    assert image.shape == (side, 2 * side, 3)
    left, right = image[:, :side], image[:, side:]
    assert left.var() > 100 and right.var() > 100


def test_custom_title_is_used(results: dict[str, ReplayResult], tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    figure = Figure(figsize=(4, 4), dpi=50)
    ax = figure.add_subplot()
    plot_map(results["baseline"], tmp_path / "small.png", title="hello", ax=ax)
    assert ax.get_title() == "hello"
    assert _read_png(tmp_path / "small.png").shape == (200, 200, 3)


def test_rigid_alignment_recovers_a_rotation_and_translation() -> None:
    rng = np.random.default_rng(0)
    source = rng.normal(size=(20, 2)) * 5
    angle = math.radians(37)
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    target = source @ rotation.T + [3.0, -2.0]
    found_rotation, found_translation = rigid_alignment(source, target)
    np.testing.assert_allclose(found_rotation, rotation, atol=1e-9)
    np.testing.assert_allclose(found_translation, [3.0, -2.0], atol=1e-9)


def test_true_path_lands_on_the_estimated_nodes(results: dict[str, ReplayResult]) -> None:
    result = results["semantic"]
    path_xy = true_path_in_estimate(result)
    assert path_xy.shape == result.truth.true_path_xy.shape
    # Every estimated node lies near the aligned true path (a short tour drifts little).
    estimated_xy = result.snapshot.top.poses()[:, :2]
    gaps = np.linalg.norm(estimated_xy[:, None] - path_xy[None], axis=2).min(axis=1)
    assert gaps.max() < 1.0


def test_label_colours_are_stable_and_distinct() -> None:
    colours = label_colours(["gym", "lobby", "hallway"])
    assert colours == label_colours(["hallway", "gym", "lobby", "gym"])
    assert len(set(colours.values())) == 3

"""The front end's local fit on real scans: where it is kept it is the window search's
optimum; a prediction several degrees off is mostly left to the search."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from core.config import EngineConfig
from core.mapping.front_end import FrontEnd
from core.mapping.local_maps import LocalMap
from core.mapping.nodes import NodeBuilder
from core.mapping.scan_matching import MatchResult, exhaustive_match
from core.se2 import between
from core.tours.io import TourReader
from core.tours.log_readers.conversion import convert_log

DATA = Path(__file__).parents[1] / "data"
CONFIG = EngineConfig()


class _Recording(FrontEnd):
    """A front end that also runs the exhaustive search of every fit's window."""

    def __init__(self) -> None:
        super().__init__(CONFIG.front_end, CONFIG.matcher, CONFIG.odometry)
        self.fits: list[tuple[MatchResult | None, MatchResult]] = []
        self.offset: np.ndarray | None = None  # added to every prediction when set

    def _fit(self, query: LocalMap, window: tuple[float, float, float]) -> MatchResult | None:
        assert self._pose is not None and self._reference is not None
        if self.offset is not None:
            self._pose = self._pose + self.offset
        exhaustive = exhaustive_match(
            self._reference,
            query,
            self._pose,
            window,
            self.matcher.config,
            self.settings.heading_sigma_rad,
        )
        fit = super()._fit(query, window)
        self.fits.append((fit, exhaustive))
        return fit


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Poses equal up to the rounding of a heading either side of +-pi."""
    return bool(np.all(np.abs(between(a, b)) < 1e-9))


def _run(tour: Path, front_end: _Recording) -> None:
    with TourReader(tour) as reader:
        builder = NodeBuilder(reader.header.laser, 2.0, CONFIG.local_map_max_range_m, front_end)
        for message in reader:
            list(builder.feed(message))


@pytest.fixture(scope="module", params=["aces_head.clf", "intel_head260.clf.gz"])
def log(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("log") / "head.jsonl"
    convert_log(DATA / request.param, out)
    return out


def test_a_kept_fit_is_the_window_searchs_optimum(log: Path) -> None:
    front_end = _Recording()
    _run(log, front_end)
    kept = [(fit, best) for fit, best in front_end.fits if fit is not None]
    assert len(kept) > 0.9 * len(front_end.fits) and len(front_end.fits) > 30
    for fit, best in kept:
        assert fit.score >= CONFIG.front_end.min_score
        assert _same(fit.pose, best.pose) and fit.score == best.score


def test_a_prediction_off_the_basin_is_left_to_the_search(log: Path) -> None:
    front_end = _Recording()
    front_end.offset = np.array([0.0, 0.0, 0.1])  # every prediction turned ~6 degrees
    _run(log, front_end)
    left = [best for fit, best in front_end.fits if fit is None]
    assert front_end.searched == len(left) > 0
    kept = [(fit, best) for fit, best in front_end.fits if fit is not None]
    # a fit short of the optimum (a climb that stopped between the prediction and it) is
    # rare and close to it: on these excerpts at most 5 of 23 (ACES), scoring 0.042 less
    differing = [best.score - fit.score for fit, best in kept if not _same(fit.pose, best.pose)]
    assert len(differing) <= 0.25 * len(kept)
    assert max(differing, default=0.0) < 0.05

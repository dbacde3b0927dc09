"""The shipped sample tours: every one readable, each as its recipe says, reproducible."""

from __future__ import annotations

from pathlib import Path

import pytest

from core.errors import UnknownTourError
from core.tours.samples import (
    CATALOG_BEGIN,
    catalog_table,
    list_sample_tours,
    load_recipe,
    make_tour,
    recipe_paths,
    resolve_tour,
    sample_tours_dir,
)
from core.tours.summary import summarize_tour

EXPECTED = {
    "stata_floor1",
    "stata_floor1_allocentric",
    "stata_floor1_spoken",
    "stata_floor8",
    "campus_large",
    "offices",
    "corridors",
    "killian_court",
    "aces",
    "intel",
    "mit_csail",
}


def test_every_recipe_has_its_tour() -> None:
    assert set(recipe_paths()) == EXPECTED
    assert set(list_sample_tours()) == EXPECTED


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_sample_tour_reads_and_matches_its_recipe(name: str) -> None:
    summary = summarize_tour(resolve_tour(name))
    recipe, _ = load_recipe(name)
    assert summary.header.name == name
    assert summary.counts["scan"] > 1000 and summary.duration_s > 0
    assert summary.header.node_spacing_m == recipe.node_spacing_m
    if recipe.kind == "simulated":
        assert summary.counts["true_pose"] == summary.counts["scan"]
        assert summary.counts["utterance"] == summary.utterances_with_meaning > 0
        region_ids = {region.id for region in summary.header.regions}
        assert region_ids, "a simulated tour carries its region map"
    elif recipe.reference:
        # a corrected log's poses cover a subset of the scans, each at a scan's time
        assert 0 < summary.counts["true_pose"] < summary.counts["scan"]


def test_sizes_stay_within_budget() -> None:
    total = sum(path.stat().st_size for path in sample_tours_dir().rglob("*") if path.is_file())
    assert total < 40e6


def test_regenerated_tour_is_identical(tmp_path: Path) -> None:
    made = make_tour("stata_floor1", tmp_path)
    assert made.path.read_bytes() == resolve_tour("stata_floor1").read_bytes()


def test_catalog_in_readme_is_current() -> None:
    readme = (sample_tours_dir() / "README.md").read_text()
    assert f"{CATALOG_BEGIN}\n{catalog_table()}\n" in readme, "run `semantic-maps make-tours`"


def test_unknown_names_are_refused() -> None:
    with pytest.raises(UnknownTourError, match="sample tours: aces, campus_large"):
        resolve_tour("gym_tour")
    with pytest.raises(UnknownTourError, match="no recipe for 'gym_tour'"):
        load_recipe("gym_tour")

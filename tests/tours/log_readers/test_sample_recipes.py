"""The two real-log recipes convert from the checked-in sources."""

from pathlib import Path

from core.tours.io import TourReader
from core.tours.log_readers import convert_recipe
from core.tours.recipes import ConvertedRecipe, NarrationSpec, load_spec

RECIPES = Path(__file__).resolve().parents[3] / "sample_tours" / "recipes"


def test_killian_recipe_converts_with_its_narration(tmp_path):
    recipe = load_spec(RECIPES / "killian_court.json", ConvertedRecipe)
    narration = load_spec(RECIPES / recipe.narration, NarrationSpec)
    assert all(0 <= entry.at_scan < 17480 for entry in narration.entries)
    report = convert_recipe(recipe, RECIPES, tmp_path / "killian.jsonl.gz")
    assert (report.scans_in_log, report.scans, report.odometry) == (17480, 8740, 17480)
    assert (report.utterances, report.narration_unplaced) == (21, 0)


def test_aces_recipe_converts_with_all_relations_matched(tmp_path):
    recipe = load_spec(RECIPES / "aces.json", ConvertedRecipe)
    report = convert_recipe(recipe, RECIPES, tmp_path / "aces.jsonl.gz")
    assert (report.scans_in_log, report.scans, report.odometry) == (7374, 7374, 7375)
    assert (report.relations_matched, report.relations_unmatched) == (1279, 0)
    with TourReader(tmp_path / "aces.jsonl.gz") as reader:
        assert reader.header.laser.range_max == 49.99
        nulls = sum(scan.ranges.count(None) for scan in reader if scan.type == "scan")
    assert nulls == 11139  # readings >= 49.99 m in aces.clf (awk count): the logger's "no return"


def test_intel_and_csail_recipes_tie_every_reference_pose_to_a_raw_scan(tmp_path):
    expected = {"intel": (13631, 910), "mit_csail": (1988, 406)}
    for name, (scans, references) in expected.items():
        recipe = load_spec(RECIPES / f"{name}.json", ConvertedRecipe)
        report = convert_recipe(recipe, RECIPES, tmp_path / f"{name}.jsonl.gz")
        assert (report.scans_in_log, report.scans) == (scans, scans)
        assert (report.true_poses, report.references_unmatched) == (references, 0)
        assert report.reference_residual_m == 0.0
        with TourReader(tmp_path / f"{name}.jsonl.gz") as reader:
            messages = list(reader)
        scan_t = {m.t for m in messages if m.type == "scan"}
        assert all(m.t in scan_t for m in messages if m.type == "true_pose")

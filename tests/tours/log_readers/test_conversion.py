import json
import shutil
from collections import Counter
from pathlib import Path

import pytest

from core.errors import ConfigError, TourFormatError
from core.tours.io import TourReader
from core.tours.log_readers import convert_log, convert_recipe, read_log
from core.tours.recipes import ConvertedRecipe, NarrationEntry, NarrationSpec

DATA = Path(__file__).resolve().parents[2] / "data"
ACES, INTEL, KILLIAN = (
    DATA / "aces_head.clf",
    DATA / "intel_head.clf.gz",
    DATA / "killian_head.rawlog.gz",
)


def _read(path: Path) -> tuple:
    with TourReader(path) as reader:
        return reader.header, list(reader)


def test_read_log_dispatches_on_suffix_and_counts():
    header, stream = read_log(INTEL)
    counts = Counter(message.type for message in stream)
    assert header.name == "intel_head" and header.laser.beam_count == 180
    assert counts == {"scan": 152, "odometry": 297}
    assert stream.stats.messages == counts
    header, stream = read_log(KILLIAN, nominal_rate_hz=2.0)
    assert header.provenance.source == "converted from MRPT rawlog"
    assert sum(1 for m in stream if m.type == "scan") == 100


def test_unknown_suffix_is_an_error(tmp_path):
    path = tmp_path / "tour.xyz"
    path.write_bytes(b"")
    with pytest.raises(TourFormatError, match="unknown log type '.xyz'"):
        read_log(path)


def test_convert_aces_excerpt_finds_relations_next_to_the_log(tmp_path):
    report = convert_log(ACES, tmp_path / "aces.jsonl", license="CC-BY-3.0")
    header, messages = _read(tmp_path / "aces.jsonl")
    counts = Counter(message.type for message in messages)
    assert counts == {"scan": 173, "odometry": 174, "true_relation": 8}
    assert (report.scans, report.odometry, report.true_relations) == (173, 174, 8)
    assert (report.relations_matched, report.relations_unmatched) == (8, 6)
    assert report.skipped_lines == (("#", 9),)
    assert header.provenance.source_files == ["aces_head.clf"]


def test_decimation_keeps_every_kth_scan_and_all_odometry(tmp_path):
    report = convert_log(ACES, tmp_path / "aces.jsonl.gz", decimate=4, auto_relations=False)
    _, messages = _read(tmp_path / "aces.jsonl.gz")
    scans = [m for m in messages if m.type == "scan"]
    assert len(scans) == report.scans == 44  # indices 0, 4, ..., 172
    assert report.scans_in_log == 173 and report.odometry == 174
    assert report.true_relations == 0


def test_narration_is_said_at_its_scans_time_even_if_decimated(tmp_path):
    first_times = [m.t for m in read_log(ACES)[1] if m.type == "scan"]
    narration = NarrationSpec(
        entries=[
            NarrationEntry(at_scan=3, text="This is the lab"),
            NarrationEntry(at_scan=8, text="We are in the hall"),
            NarrationEntry(at_scan=9999, text="never"),
        ]
    )
    report = convert_log(ACES, tmp_path / "t.jsonl", decimate=2, narration=narration)
    _, messages = _read(tmp_path / "t.jsonl")
    said = [(m.t, m.text) for m in messages if m.type == "utterance"]
    assert said == [(first_times[3], "This is the lab"), (first_times[8], "We are in the hall")]
    assert (report.utterances, report.narration_unplaced) == (2, 1)


def test_narration_entry_without_at_scan_is_a_config_error(tmp_path):
    narration = NarrationSpec(entries=[NarrationEntry(at_waypoint=2, text="Here")])
    with pytest.raises(ConfigError, match="needs at_scan"):
        convert_log(ACES, tmp_path / "t.jsonl", narration=narration)


def test_convert_recipe_resolves_paths_against_base_dir(tmp_path):
    shutil.copy(ACES, tmp_path / "log.clf")
    shutil.copy(DATA / "aces_head.relations", tmp_path / "log.relations")
    (tmp_path / "narration.json").write_text(
        json.dumps({"entries": [{"at_scan": 10, "text": "This is the entrance"}]})
    )
    recipe = ConvertedRecipe(
        name="mini",
        description="d",
        mirrors="none",
        log="log.clf",
        relations="log.relations",
        narration="narration.json",
        decimate=2,
        node_spacing_m=2.5,
        license="CC-BY-3.0",
        attribution="Beeson",
    )
    report = convert_recipe(recipe, tmp_path, tmp_path / "out.jsonl")
    header, messages = _read(tmp_path / "out.jsonl")
    assert (header.name, header.node_spacing_m, header.provenance.attribution) == (
        "mini",
        2.5,
        "Beeson",
    )
    assert (report.scans, report.true_relations, report.utterances) == (87, 8, 1)

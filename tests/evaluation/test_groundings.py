"""The groundings report: anticipatory descriptions on the offices tour, and its counts."""

from __future__ import annotations

import pytest

from core.config import EngineConfig
from core.evaluation.groundings import GroundingEntry, grounding_summary
from core.evaluation.replay import replay
from core.tours.samples import resolve_tour


def test_anticipatory_descriptions_wait_for_the_places_they_describe() -> None:
    result = replay(resolve_tour("offices"), EngineConfig(particles=3), name="offices")
    report = result.to_dict()["groundings"]
    visited = [g for g in report if g["anticipatory"] and g["meant_region_first_node"] is not None]
    assert len(visited) == 5
    # said before the robot got there, applied only once it had been there ...
    assert all(
        g["said_at_node"] < g["meant_region_first_node"] <= g["applied_at_node"] for g in visited
    )
    # ... and, for most, to the place the guide meant
    assert sum(g["correct"] for g in visited) >= 3
    assert all(g["correct"] == (g["figure_region"] == g["meant_region"]) for g in report)
    first = report[0]
    assert first["meant_region"] == "conf32" and first["meant_region_first_node"] is None
    summary = result.metrics["allocentric"]
    assert summary == grounding_summary(report)
    assert summary["anticipatory_applied_after_visit"] == 5
    assert summary["descriptions"] == len(report) == 7


def meant(applied: int | None, first: int | None, anticipatory: bool) -> GroundingEntry:
    """An entry with a meaning; once applied, correct when even, share = node / 100."""
    made: GroundingEntry = {
        "text": "The lab is down the hallway",
        "said_at_node": 3,
        "applied_at_node": applied,
        "meant_region": "lab",
        "anticipatory": anticipatory,
        "meant_region_first_node": first,
    }
    if applied is not None:
        made["correct"] = applied % 2 == 0
        made["share_in_meant_region"] = applied / 100
    return made


def test_summary_counts_entries_with_meanings() -> None:
    without_meaning: GroundingEntry = {"text": "x", "said_at_node": 0, "applied_at_node": 4}
    report = [
        without_meaning,
        meant(applied=10, first=8, anticipatory=True),  # applied after the visit
        meant(applied=5, first=8, anticipatory=True),  # applied before reaching it
        meant(applied=None, first=8, anticipatory=True),  # still waiting
        meant(applied=20, first=None, anticipatory=False),  # never reached, not anticipatory
    ]
    assert grounding_summary(report) == {
        "descriptions": 4,
        "applied": 3,
        "correct": 2,
        "anticipatory": 3,
        "anticipatory_applied_after_visit": 1,
        "mean_share_in_meant_region": pytest.approx((0.10 + 0.05 + 0.20) / 3),
    }


def test_summary_without_applied_descriptions_has_no_mean_share() -> None:
    summary = grounding_summary([meant(applied=None, first=None, anticipatory=True)])
    assert summary == {
        "descriptions": 1,
        "applied": 0,
        "correct": 0,
        "anticipatory": 1,
        "anticipatory_applied_after_visit": 0,
    }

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
    applied = [g for g in report if g["applied_at_node"] is not None]
    visited = [g for g in report if g["anticipatory"] and g["meant_region_first_node"] is not None]
    assert len(visited) == 5
    # said before the robot got there, applied only once it had been there ...
    assert all(
        g["said_at_node"] < g["meant_region_first_node"] <= g["applied_at_node"]
        for g in visited
        if g in applied
    )
    # ... and, for most, to the place the guide meant
    assert sum(g.get("correct", False) for g in visited) >= 4
    assert all(g["correct"] == (g["figure_region"] == g["meant_region"]) for g in applied)
    # the conference room next to Carrie's office is never visited: it stays queued
    (unvisited,) = [g for g in report if g["meant_region_first_node"] is None]
    assert unvisited["meant_region"] == "conf32" and unvisited["applied_at_node"] is None
    assert report[: len(applied)] == applied  # the waiting ones come last
    assert not any(g["early"] for g in applied)
    summary = result.metrics["allocentric"]
    assert summary == grounding_summary(report)
    assert summary["never_visited"] == 1 and summary["never_visited_delta"] == 0.0
    assert summary["applied_early"] == 0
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
        made["total_delta"] = applied / 10
        made["early"] = first is None or applied < first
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
        "applied_early": 2,  # before reaching it, and never reached
        "never_visited": 1,
        "never_visited_delta": pytest.approx(2.0),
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
        "applied_early": 0,
        "never_visited": 1,
        "never_visited_delta": 0.0,
    }

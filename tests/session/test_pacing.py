"""Replay pacing: deadlines from tour times, re-anchored after a control or a long lag."""

from __future__ import annotations

import math

import pytest

from app.session.pacing import MAX_LAG_S, Pacer


class Clock:
    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


def test_messages_are_due_at_tour_time_over_speed() -> None:
    clock = Clock()
    pacer = Pacer(2.0, clock)
    assert pacer.wait_s(10.0) == 0  # the first message anchors the clock
    assert pacer.wait_s(11.0) == pytest.approx(0.5)
    clock.now_s += 0.2
    assert pacer.wait_s(11.0) == pytest.approx(0.3)


def test_falling_behind_re_anchors_instead_of_racing() -> None:
    clock = Clock()
    pacer = Pacer(1.0, clock)
    pacer.wait_s(0.0)
    clock.now_s += 1.0 + MAX_LAG_S + 0.5  # processing stalled
    assert pacer.wait_s(1.0) == 0
    assert pacer.wait_s(1.5) == pytest.approx(0.5)  # timed from the new anchor


def test_reanchor_and_full_speed() -> None:
    clock = Clock()
    pacer = Pacer(1.0, clock)
    pacer.wait_s(0.0)
    pacer.reanchor()
    assert pacer.wait_s(50.0) == 0 and pacer.wait_s(51.0) == pytest.approx(1.0)
    assert Pacer(math.inf, clock).wait_s(1e6) == 0

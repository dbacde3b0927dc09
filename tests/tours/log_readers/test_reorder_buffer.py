import pytest

from core.tours.log_readers.reorder_buffer import (
    ReorderBuffer,
    check_scan_times,
    synthesized_time,
)


def test_items_within_the_window_come_out_sorted_and_stable():
    pairs = [(0.0, "a"), (1.0, "b"), (0.5, "c"), (1.0, "d"), (3.5, "e"), (3.0, "f")]
    buffer: ReorderBuffer[str] = ReorderBuffer(window_s=2.0)
    assert list(buffer.ordered(pairs)) == [
        (0.0, "a"),
        (0.5, "c"),
        (1.0, "b"),
        (1.0, "d"),
        (3.0, "f"),
        (3.5, "e"),
    ]
    assert buffer.clamped == 0


def test_item_later_than_the_window_is_clamped_to_the_last_released_time():
    buffer: ReorderBuffer[str] = ReorderBuffer(window_s=1.0)
    out = list(
        buffer.ordered([(0.0, "a"), (5.0, "b"), (1.0, "in time"), (-1.0, "late"), (6.0, "c")])
    )
    assert out == [(0.0, "a"), (1.0, "in time"), (1.0, "late"), (5.0, "b"), (6.0, "c")]
    assert buffer.clamped == 1


def test_clamp_amount_is_measured():
    buffer: ReorderBuffer[str] = ReorderBuffer(window_s=1.0)
    out = list(buffer.ordered([(0.0, "a"), (3.0, "b"), (5.0, "c"), (2.5, "late")]))
    assert out == [(0.0, "a"), (3.0, "b"), (3.0, "late"), (5.0, "c")]
    assert buffer.clamped == 1
    assert buffer.max_clamp_s == pytest.approx(0.5)


def test_memory_is_bounded_by_the_window_not_the_stream():
    buffer: ReorderBuffer[int] = ReorderBuffer(window_s=2.0)
    held = []
    for k in range(10_000):
        buffer.push(k * 0.1, k)  # 10 Hz: about 20 items per 2 s window
        held.append(len(buffer._heap))
    assert max(held) <= 21
    assert len(buffer.flush()) == held[-1]


def test_negative_window_is_rejected():
    with pytest.raises(ValueError):
        ReorderBuffer(window_s=-1.0)


def test_scan_times_kept_when_most_advance_and_few_are_late():
    jittered = [0.0, 0.2, 0.15, 0.4, 0.6, 0.55, 0.8]  # intel.clf-like steps back of 0.05 s
    check = check_scan_times(jittered, window_s=2.0)
    assert check.usable and check.reason == "4 of 6 steps advance, 0 of 7 scans late"


@pytest.mark.parametrize(
    "times, reason",
    [
        ([1.13486e9] * 5, "0 of 4 steps advance, 0 of 5 scans late"),  # printed with %g
        ([-0.4, -0.9, -1.3, -1.8], "0 of 3 steps advance, 3 of 4 scans late"),  # runs backwards
        ([0.0, 4.29497e9, 0.4, 0.6, 0.8, 1.0], "4 of 5 steps advance, 4 of 6 scans late"),
    ],
)
def test_scan_times_replaced_when_they_cannot_order_the_log(times, reason):
    check = check_scan_times(times, window_s=0.2)
    assert not check.usable and check.reason == reason


def test_synthesized_time_is_scans_before_over_rate():
    assert [synthesized_time(k, 5.0) for k in range(3)] == pytest.approx([0.0, 0.2, 0.4])

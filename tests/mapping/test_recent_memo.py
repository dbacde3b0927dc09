"""RecentMemo keeps its newest entries only, and behaves as a dict otherwise."""

from __future__ import annotations

import pytest

from core.mapping.recent_memo import RecentMemo


def test_the_oldest_entry_is_dropped_once_the_memo_is_full() -> None:
    memo: RecentMemo[int, str] = RecentMemo(3)
    for k in range(5):
        memo[k] = str(k)
    assert list(memo.items()) == [(2, "2"), (3, "3"), (4, "4")]
    memo[3] = "three"  # replacing an entry drops nothing
    assert list(memo) == [2, 3, 4] and memo[3] == "three" and len(memo) == 3
    assert 0 not in memo and memo.get(1) is None


def test_a_memo_holds_at_least_one_entry() -> None:
    with pytest.raises(ValueError):
        RecentMemo(0)

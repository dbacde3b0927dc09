"""A dict that keeps only its newest entries: memos that must not grow with the tour.

The engine's memos are keyed by things that change at every node (a pose graph's poses,
its topology), so old entries are never asked for again; ``RecentMemo`` drops the oldest
entry once it holds ``size``, the way ``match_memo.MapMemo`` does. Dropping only costs a
recomputation of the same function of the same key.
"""

from __future__ import annotations

from typing import TypeVar

_K = TypeVar("_K")
_V = TypeVar("_V")

# Entries a grounding memo keeps: a node asks for at most particles x queued descriptions
# of them (100 x a few tens), and nothing older is asked for again.
GROUNDING_MEMO = 4096


class RecentMemo(dict[_K, _V]):
    """A dict of at most ``size`` entries, the oldest inserted dropped first."""

    def __init__(self, size: int = GROUNDING_MEMO) -> None:
        super().__init__()
        if size < 1:
            raise ValueError(f"a memo holds at least one entry, not {size}")
        self.size = size

    def __setitem__(self, key: _K, value: _V) -> None:
        if key not in self:
            while len(self) >= self.size:
                del self[next(iter(self))]
        super().__setitem__(key, value)

"""The semantic layer: a Dirichlet over the label vocabulary for every node (eq. 13, 20).

Each node's parameters are ``alpha0 + counts[node]``: the prior ``alpha0`` (0.2 in the
paper) for every label, plus what language added (Δα). The vocabulary grows as new labels
are heard; it is shared by all particles (it only ever grows), the counts are not.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

# Whether an edge carries a directly heard label from one end to the other:
# (source, target, label) -> bool
Carries = Callable[[int, int, int], bool]

ALPHA0 = 0.2
PROPAGATED_DELTA = 0.5


class Vocabulary:
    """Labels heard so far, in order of first mention; append-only."""

    def __init__(self) -> None:
        self._labels: list[str] = []
        self._index: dict[str, int] = {}

    def index(self, label: str) -> int:
        """The label's column, adding it if new."""
        if label not in self._index:
            self._index[label] = len(self._labels)
            self._labels.append(label)
        return self._index[label]

    def find(self, label: str) -> int | None:
        return self._index.get(label)

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self._labels)

    def __len__(self) -> int:
        return len(self._labels)


class NodeLabels:
    """Per-node Dirichlet counts of one particle, with which labels each node heard directly."""

    def __init__(self, alpha0: float = ALPHA0) -> None:
        self.alpha0 = alpha0
        self._counts = np.zeros((0, 0))
        self._direct: list[frozenset[int]] = []
        self._changed: set[int] = set()
        # (source, label) -> ((target, Δα), ...): what propagation carried from a direct label
        self._carried: dict[tuple[int, int], tuple[tuple[int, float], ...]] = {}
        # label (None: any) -> (nodes,) bool of the nodes that heard it directly, read-only,
        # made on demand, grown with the nodes, dropped when what was heard directly changes
        self._heard: dict[int | None, np.ndarray] = {}

    @property
    def node_count(self) -> int:
        return len(self._direct)

    def add_node(self) -> int:
        """Append a node with the uniform prior; returns its id."""
        self._counts = np.vstack([self._counts, np.zeros((1, self._counts.shape[1]))])
        self._direct.append(frozenset())
        self._heard = {label: _appended(mask) for label, mask in self._heard.items()}
        return self.node_count - 1

    def _ensure_columns(self, size: int) -> None:
        missing = size - self._counts.shape[1]
        if missing > 0:
            self._counts = np.hstack([self._counts, np.zeros((self.node_count, missing))])

    def observe(self, node: int, label: int, delta: float, direct: bool = True) -> None:
        """Add Δα to one label of one node (eq. 20); ``direct`` marks a language observation."""
        self._ensure_columns(label + 1)
        self._counts[node, label] += delta
        self._changed.add(node)
        if direct:
            self._direct[node] = self._direct[node] | {label}
            self._heard = {}

    def observe_many(self, label: int, deltas: np.ndarray) -> None:
        """Add Δα[node] to ``label`` for every node at once (allocentric groundings)."""
        self._ensure_columns(label + 1)
        self._counts[: len(deltas), label] += deltas
        self._changed.update(int(k) for k in np.flatnonzero(deltas))

    def propagate(
        self, i: int, j: int, delta: float = PROPAGATED_DELTA, carries: Carries | None = None
    ) -> None:
        """A new edge i–j: labels heard directly at one end flow to the other with Δα, those
        ``carries(source, target, label)`` accepts (all when None); each flow is recorded."""
        for source, target in ((i, j), (j, i)):
            for label in sorted(self._direct[source]):
                if carries is not None and not carries(source, target, label):
                    continue
                self.observe(target, label, delta, direct=False)
                key = (source, label)
                self._carried[key] = (*self._carried.get(key, ()), (target, delta))

    def carried(self, source: int, label: int) -> tuple[tuple[int, float], ...]:
        """(target, Δα) of every propagation of ``label`` heard directly at ``source``."""
        return self._carried.get((source, label), ())

    def alphas(self, vocabulary_size: int) -> np.ndarray:
        """Dirichlet parameters, shape (nodes, vocabulary_size)."""
        self._ensure_columns(vocabulary_size)
        return self.alpha0 + self._counts[:, :vocabulary_size]

    def distributions(self, vocabulary_size: int) -> np.ndarray:
        """Expected label distribution of every node (the Dirichlet mean), rows sum to 1."""
        if vocabulary_size == 0:
            return np.zeros((self.node_count, 0))
        alphas = self.alphas(vocabulary_size)
        return alphas / alphas.sum(axis=1, keepdims=True)

    def evidence(self, vocabulary_size: int) -> np.ndarray:
        """What language added above the prior, shape (nodes, vocabulary_size); a copy."""
        self._ensure_columns(vocabulary_size)
        return self._counts[:, :vocabulary_size].copy()

    def informative(self) -> np.ndarray:
        """Boolean mask of nodes whose distribution is not uniform, shape (nodes,)."""
        if self._counts.shape[1] == 0:
            return np.zeros(self.node_count, dtype=bool)
        return self._counts.max(axis=1) > 0.0

    def take_changed(self) -> set[int]:
        """Nodes whose counts changed since the last call (semantic proposals start there)."""
        changed, self._changed = self._changed, set()
        return changed

    def forget_direct(self, node: int, label: int) -> None:
        """The node no longer heard ``label`` directly (its utterance was undone); what it
        propagated is no longer recorded (the caller takes it back first, ``carried``)."""
        self._direct[node] = self._direct[node] - {label}
        self._carried.pop((node, label), None)
        self._heard = {}

    def directly_observed(self, node: int) -> frozenset[int]:
        return self._direct[node]

    def direct_labels(self) -> tuple[frozenset[int], ...]:
        """Per node, the labels it heard directly (language, not propagation)."""
        return tuple(self._direct)

    def heard(self, label: int | None = None) -> np.ndarray:
        """The nodes (nodes,) bool that heard ``label`` directly (None: any label); read-only."""
        if label not in self._heard:
            sets = self._direct
            mask = np.fromiter(
                (bool(s) if label is None else label in s for s in sets), bool, len(sets)
            )
            mask.setflags(write=False)
            self._heard[label] = mask
        return self._heard[label]

    def copy(self) -> NodeLabels:
        twin = NodeLabels(self.alpha0)
        twin._counts = self._counts.copy()
        twin._direct = list(self._direct)
        twin._changed = set(self._changed)
        twin._carried = dict(self._carried)  # values are tuples: replaced, never mutated
        twin._heard = dict(self._heard)  # read-only arrays
        return twin


def _appended(mask: np.ndarray) -> np.ndarray:
    """``mask`` and a new node that heard nothing, read-only."""
    grown = np.append(mask, False)
    grown.setflags(write=False)
    return grown


def cosine_similarity(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Cosine similarity of distribution p (K,) with each row of q (n, K), shape (n,)."""
    norms = np.linalg.norm(q, axis=1) * np.linalg.norm(p)
    return np.divide(q @ p, norms, out=np.zeros(len(q)), where=norms > 0)

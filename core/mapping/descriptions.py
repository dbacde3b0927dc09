"""A queued allocentric description and where it landed (``core.mapping.allocentric``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.language.parser import Clause

MIN_DELTA = 0.05  # figure likelihoods below this are not written into the labels
RELATIVE_FLOOR = 0.5  # ... nor those below this share of the best (keeps the smear local)


@dataclass(frozen=True)
class QueuedDescription:
    """An allocentric clause waiting to be grounded, with where the robot was when said."""

    clause: Clause
    text: str
    robot_node: int

    def __str__(self) -> str:
        return f"{self.text!r} (said at node {self.robot_node})"


@dataclass(frozen=True)
class Grounding:
    """Where a description landed in one particle: figure likelihood per node."""

    description: QueuedDescription
    figure_likelihoods: np.ndarray
    applied_at_node: int
    place_posterior: np.ndarray  # (n,) p(the node lies in the figure's place)

    @property
    def best_node(self) -> int:
        return int(np.argmax(self.figure_likelihoods))

    def deltas(self) -> np.ndarray:
        """Δα (n,) written into the figure's label: the likelihoods above the floors, each
        capped by the place posterior (and then still above ``MIN_DELTA``), else 0."""
        likelihoods = self.figure_likelihoods
        deltas = np.minimum(likelihoods, self.place_posterior)
        floor = max(MIN_DELTA, RELATIVE_FLOOR * likelihoods.max())
        return np.where((likelihoods >= floor) & (deltas >= MIN_DELTA), deltas, 0.0)

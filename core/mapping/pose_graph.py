"""One particle's Gaussian over node poses: GTSAM iSAM2 behind a numpy interface.

This is the only module of ``core`` that imports gtsam (house rule 5). Poses are
``(x, y, theta)`` arrays: ``T_world_node`` for node poses, ``T_i_j`` for the pose of node j
in node i's frame; covariances are 3x3 in (x, y, theta) of the tangent space, which is
GTSAM's Pose2 convention.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import gtsam
import numpy as np

PRIOR_SIGMAS = np.array([1e-3, 1e-3, 1e-4])


@dataclass(frozen=True)
class Constraint:
    """A relative-pose measurement between two nodes: T_i_j with its 3x3 covariance."""

    i: int
    j: int
    T_i_j: np.ndarray
    covariance: np.ndarray


def _pose(T: Sequence[float] | np.ndarray) -> gtsam.Pose2:
    return gtsam.Pose2(float(T[0]), float(T[1]), float(T[2]))


def _array(pose: gtsam.Pose2) -> np.ndarray:
    return np.array([pose.x(), pose.y(), pose.theta()])


class PoseGraph:
    """Node poses as a Gaussian in canonical form, updated incrementally (iSAM2).

    Node ids are consecutive integers from 0; node 0 is anchored by a tight prior.
    ``copy()`` gives an independent graph (GTSAM's ISAM2 copy constructor).
    """

    def __init__(self, T_world_first: Sequence[float] | np.ndarray | None = None) -> None:
        self._isam = gtsam.ISAM2()
        self._count = 0  # nodes: keys 0..count-1
        self._estimate, self._fresh = np.zeros((0, 3)), True  # poses, valid when fresh
        self._marginals = np.zeros((0, 3, 3))
        self._stale_since: int | None = None  # node count when a loop closure made them stale
        self._relatives: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        if T_world_first is not None:
            graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
            graph.add(
                gtsam.PriorFactorPose2(
                    0, _pose(T_world_first), gtsam.noiseModel.Diagonal.Sigmas(PRIOR_SIGMAS)
                )
            )
            values.insert(0, _pose(T_world_first))
            self._update(graph, values)

    @property
    def node_count(self) -> int:
        return self._count

    def add_node(self, temporal: Constraint, extra: Sequence[Constraint] = ()) -> None:
        """Add node ``temporal.j`` (= node_count) from its temporal edge, plus loop closures."""
        if temporal.j != self.node_count or temporal.i >= temporal.j:
            raise ValueError(
                f"new node must be {self.node_count}, got edge {temporal.i}->{temporal.j}"
            )
        values = gtsam.Values()
        guess = self._pose_of(temporal.i).compose(_pose(temporal.T_i_j))
        values.insert(temporal.j, guess)
        self._update(self._factors([temporal, *extra]), values)
        if extra:
            self._mark_stale()

    def add_constraints(self, constraints: Sequence[Constraint]) -> None:
        """Add edges between existing nodes (loop closures) and re-solve."""
        if constraints:
            self._update(self._factors(constraints), gtsam.Values())
            self._mark_stale()

    def _factors(self, constraints: Sequence[Constraint]) -> gtsam.NonlinearFactorGraph:
        graph = gtsam.NonlinearFactorGraph()
        for c in constraints:
            noise = gtsam.noiseModel.Gaussian.Covariance(np.asarray(c.covariance, dtype=float))
            graph.add(gtsam.BetweenFactorPose2(c.i, c.j, _pose(c.T_i_j), noise))
        return graph

    def _update(self, graph: gtsam.NonlinearFactorGraph, values: gtsam.Values) -> None:
        self._isam.update(graph, values)
        self._relatives = {}
        # getDelta() back-substitutes now, exactly as calculateEstimate() would: iSAM2's
        # delta is lazy, and with its wildfire threshold one back-substitution after two
        # updates is not the same floats as one after each. Retracting every node waits
        # until a pose is read (after a loop closure, often not before the next node).
        self._isam.getDelta()
        self._count += values.size()
        self._fresh = False

    @property
    def _poses(self) -> np.ndarray:
        if not self._fresh:
            estimate = self._isam.calculateEstimate()
            # keys are 0..count-1, and extractPose2 lists (x, y, theta) in key order
            poses = np.asarray(gtsam.utilities.extractPose2(estimate)).reshape(self._count, 3)
            self._estimate, self._fresh = poses, True
        return self._estimate

    def _pose_of(self, node: int) -> gtsam.Pose2:
        """Node's mean as a Pose2 built from (x, y, theta), as from ``poses()``."""
        if self._fresh:
            return _pose(self._estimate[node])
        return _pose(_array(self._isam.calculateEstimatePose2(node)))

    def poses(self) -> np.ndarray:
        """Mean node poses T_world_node, shape (n, 3). A copy: callers cannot mutate us."""
        return self._poses.copy()

    def pose(self, node: int) -> np.ndarray:
        return self._poses[node].copy()

    def marginal_covariance(self, node: int) -> np.ndarray:
        """3x3 covariance of one node's pose, in that node's tangent space."""
        return np.asarray(self._isam.marginalCovariance(node))

    def _mark_stale(self) -> None:
        if self._stale_since is None:
            self._stale_since = self.node_count

    def marginal_covariances(self, refresh_every: int = 1) -> np.ndarray:
        """Every node's 3x3 marginal, shape (n, 3, 3); cached.

        Appending a node by one edge leaves the older marginals unchanged; a loop closure
        shrinks them. With ``refresh_every`` k > 1 the older ones are recomputed only k
        nodes after a loop closure: until then they are a little too large, which errs
        towards proposing (distance-based proposals are their only use).
        """
        if (
            self._stale_since is not None
            and self.node_count - self._stale_since >= refresh_every - 1
        ):
            self._marginals, self._stale_since = self._marginals[:0], None
        known = len(self._marginals)
        if known < self.node_count:
            fresh = [self.marginal_covariance(k) for k in range(known, self.node_count)]
            self._marginals = np.concatenate([self._marginals, np.array(fresh)])
        return self._marginals.copy()

    def current_marginals(self) -> np.ndarray:
        """Every node's marginal (n, 3, 3) as of now, leaving the cache as it is: what a
        snapshot reads, so that looking at the map never changes what the engine reads."""
        cached = self._marginals if self._stale_since is None else self._marginals[:0]
        fresh = [self.marginal_covariance(k) for k in range(len(cached), self.node_count)]
        return np.concatenate([cached, np.array(fresh).reshape(-1, 3, 3)])

    def joint_covariance(self, i: int, j: int) -> np.ndarray:
        """6x6 joint covariance of nodes i and j (i's block first)."""
        keys = gtsam.KeyVector([i, j])
        return np.asarray(self._isam.jointMarginalCovariance(keys).fullMatrix())

    def relative(self, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
        """Mean and 3x3 covariance of T_i_j, linearized: the prior for matching i and j.
        Kept until the next update (verification and weighting both ask; copies too)."""
        known = self._relatives.get((i, j))
        if known is None:
            known = self._relatives[(i, j)] = self._relative(i, j)
        return known[0].copy(), known[1].copy()

    def prefetch_relatives(self, pairs: Iterable[tuple[int, int]]) -> None:
        """Fill ``relative``'s cache for the pairs (i, j) not in it yet, with one joint
        covariance over every node of the pairs that share their j (the new node): one
        Bayes-tree query instead of one per pair. The blocks equal the per-pair ones to
        about 1e-12 relative, not to the bit; a j with one pair gets the per-pair call."""
        olds: dict[int, list[int]] = {}
        for i, j in pairs:
            if (i, j) not in self._relatives and i not in olds.setdefault(j, []):
                olds[j].append(i)
        for j, group in olds.items():
            if len(group) == 1:
                self._relatives[(group[0], j)] = self._relative(group[0], j)
                continue
            group.sort()
            keys = gtsam.KeyVector([*group, j])
            joint = np.asarray(self._isam.jointMarginalCovariance(keys).fullMatrix())
            last = slice(3 * len(group), 3 * len(group) + 3)
            for n, i in enumerate(group):
                own, block = slice(3 * n, 3 * n + 3), np.empty((6, 6))
                block[:3, :3], block[:3, 3:] = joint[own, own], joint[own, last]
                block[3:, :3], block[3:, 3:] = joint[last, own], joint[last, last]
                self._relatives[(i, j)] = self._relative(i, j, block)

    def _relative(
        self, i: int, j: int, joint: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        pose_i, pose_j = _pose(self._poses[i]), _pose(self._poses[j])
        T_i_j = pose_i.between(pose_j)
        # d(T_i_j) = -Ad(T_j_i) d(T_i) + d(T_j), both in the nodes' own tangent spaces
        H_i = -np.asarray(T_i_j.inverse().AdjointMap())
        jacobian = np.hstack([H_i, np.eye(3)])
        joint = self.joint_covariance(i, j) if joint is None else joint
        covariance = jacobian @ joint @ jacobian.T
        return _array(T_i_j), 0.5 * (covariance + covariance.T)

    def copy(self) -> PoseGraph:
        """An independent deep copy: updating one never changes the other."""
        twin = PoseGraph.__new__(PoseGraph)
        twin._isam = gtsam.ISAM2(self._isam)
        twin._count, twin._fresh = self._count, self._fresh
        twin._estimate = self._estimate.copy()
        twin._marginals = self._marginals.copy()
        twin._stale_since = self._stale_since
        twin._relatives = dict(self._relatives)  # values are never handed out, only copies
        return twin

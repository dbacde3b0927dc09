"""One particle's Gaussian over node poses: GTSAM iSAM2 behind a numpy interface.

This is the only module of ``core`` that imports gtsam (house rule 5). Poses are
``(x, y, theta)`` arrays: ``T_world_node`` for node poses, ``T_i_j`` for the pose of node j
in node i's frame; covariances are 3x3 in (x, y, theta) of the tangent space, which is
GTSAM's Pose2 convention.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property

import gtsam
import numpy as np

from core.mapping import marginal_kernels
from core.mapping.linear_graph import ANCHOR, FactorTable
from core.mapping.relative_priors import group_priors

PRIOR_SIGMAS = np.array([1e-3, 1e-3, 1e-4])
Pair = tuple[int, int]  # (i, j), i < j: the prior of T_i_j


@dataclass(frozen=True)
class Constraint:
    """A relative-pose measurement between two nodes: T_i_j with its 3x3 covariance."""

    i: int
    j: int
    T_i_j: np.ndarray
    covariance: np.ndarray

    # Built once per constraint, however many graphs add it (a node's temporal edge goes
    # into every distinct graph state): GTSAM's factor (immutable, so graphs can share it)
    # and the bytes the state key digests. The fields must not be mutated after use.
    @cached_property
    def factor(self) -> gtsam.BetweenFactorPose2:
        noise = gtsam.noiseModel.Gaussian.Covariance(np.asarray(self.covariance, dtype=float))
        return gtsam.BetweenFactorPose2(self.i, self.j, _pose(self.T_i_j), noise)

    @cached_property
    def field_bytes(self) -> bytes:
        fields = [self.i, self.j, *self.T_i_j, *np.ravel(self.covariance)]
        return np.array(fields, dtype=float).tobytes()


def _pose(T: Sequence[float] | np.ndarray) -> gtsam.Pose2:
    return gtsam.Pose2(float(T[0]), float(T[1]), float(T[2]))


def _array(pose: gtsam.Pose2) -> np.ndarray:
    return np.array([pose.x(), pose.y(), pose.theta()])


class PoseGraph:
    """Node poses as a Gaussian in canonical form, updated incrementally (iSAM2).

    Node ids are consecutive integers from 0; node 0 is anchored by a tight prior.
    ``copy()`` gives an independent graph (GTSAM's ISAM2 copy constructor). ``state_key``
    names the updates made so far: graphs with equal keys hold the same floats.
    """

    def __init__(self, T_world_first: Sequence[float] | np.ndarray | None = None) -> None:
        self._isam = gtsam.ISAM2()
        self._count = 0  # nodes: keys 0..count-1
        self._estimate, self._fresh = np.zeros((0, 3)), True  # poses, valid when fresh
        self._marginals = np.zeros((0, 3, 3))
        self._stale_since: int | None = None  # node count when a loop closure made them stale
        self._relatives: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self._planned: dict[tuple[int, int], tuple[int, ...]] = {}  # pair -> its group's olds
        self._table = FactorTable()  # what each factor adds to the Jacobian, for refreshes
        start = np.asarray([] if T_world_first is None else T_world_first, dtype=float)
        self.state_key = _digest(b"", start=start.tobytes())
        if T_world_first is not None:
            graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
            graph.add(
                gtsam.PriorFactorPose2(
                    0, _pose(T_world_first), gtsam.noiseModel.Diagonal.Sigmas(PRIOR_SIGMAS)
                )
            )
            values.insert(0, _pose(T_world_first))
            self._update(graph, values)
            self._table.append(ANCHOR, 0, start, np.diag(PRIOR_SIGMAS**2))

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
        self.state_key = _digest(self.state_key, [temporal, *extra])
        if extra:
            self._mark_stale()

    def add_constraints(self, constraints: Sequence[Constraint]) -> None:
        """Add edges between existing nodes (loop closures) and re-solve."""
        if constraints:
            self._update(self._factors(constraints), gtsam.Values())
            self.state_key = _digest(self.state_key, constraints)
            self._mark_stale()

    def _factors(self, constraints: Sequence[Constraint]) -> gtsam.NonlinearFactorGraph:
        """GTSAM's factors of ``constraints``, each also recorded in the factor table (the
        refreshes' Jacobian): every caller hands them to iSAM2."""
        graph = gtsam.NonlinearFactorGraph()
        for c in constraints:
            graph.add(c.factor)
            self._table.append(c.i, c.j, c.T_i_j, c.covariance)
        return graph

    def _update(self, graph: gtsam.NonlinearFactorGraph, values: gtsam.Values) -> None:
        self._isam.update(graph, values)
        self._relatives, self._planned = {}, {}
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
        towards proposing (distance-based proposals are their only use). iSAM2 may
        relinearize on any update, so a kept marginal can differ from a fresh one (intel:
        up to 10 % of an entry, 4e-5 in a proposal probability).
        """
        if (
            self._stale_since is not None
            and self.node_count - self._stale_since >= refresh_every - 1
        ):
            self._marginals, self._stale_since = self._marginals[:0], None
        if len(self._marginals) < self.node_count:
            self._marginals = self._extended(self._marginals)
        return self._marginals.copy()

    def _extended(self, cached: np.ndarray) -> np.ndarray:
        """The first marginals ``cached`` and the rest: every one at once from the linear
        graph when none is known (its Jacobian from ``linear_graph``, the marginals from
        ``marginal_kernels``, equal to GTSAM's to rounding, up to its ``MAX_NODES``), else
        key by key."""
        if len(cached) == 0 and 1 < self._count <= marginal_kernels.MAX_NODES:
            point = gtsam.utilities.extractPose2(self._isam.getLinearizationPoint())
            rows, cols, values = self._table.triplets(point)
            return marginal_kernels.marginals(rows, cols, values, self._count)
        fresh = [self.marginal_covariance(k) for k in range(len(cached), self._count)]
        return np.concatenate([cached, np.array(fresh).reshape(-1, 3, 3)])

    def cache_key(self) -> tuple[bytes, int | None, int]:
        """``state_key`` and what the marginals' cache holds: graphs with equal keys answer
        every query with the same floats, now and after the same updates."""
        return self.state_key, self._stale_since, len(self._marginals)

    def adopt_marginals(self, twin: PoseGraph) -> None:
        """Take the marginals a graph in this same state (``state_key``) has cached: what
        ``marginal_covariances`` would have left here, without recomputing them."""
        if twin.state_key != self.state_key:
            raise ValueError("a twin must be in the same state (state_key)")
        self._marginals, self._stale_since = twin._marginals, twin._stale_since

    def current_marginals(self) -> np.ndarray:
        """Every node's marginal (n, 3, 3) as of now, leaving the cache as it is: what a
        snapshot reads, so that looking at the map never changes what the engine reads."""
        return self._extended(self._marginals if self._stale_since is None else self._marginals[:0])

    def joint_covariance(self, i: int, j: int) -> np.ndarray:
        """6x6 joint covariance of nodes i and j (i's block first)."""
        keys = gtsam.KeyVector([i, j])
        return np.asarray(self._isam.jointMarginalCovariance(keys).fullMatrix())

    def relative(self, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
        """Mean and 3x3 covariance of T_i_j, linearized: the prior for matching i and j.
        Kept until the next update (verification and weighting both ask; copies too). A
        pair of a planned group is computed with its whole group (``plan_relatives``)."""
        known = self._relatives.get((i, j))
        if known is None:
            self._fill(self._planned.get((i, j), (i,)), j)
            known = self._relatives[(i, j)]
        return known[0].copy(), known[1].copy()

    def plan_relatives(
        self, groups: Iterable[Sequence[Pair]], twins: Sequence[PoseGraph] = (), keep: bool = False
    ) -> None:
        """Until the next update, ``relative`` computes a pair of a group (pairs (i, j) with
        one j) together with the whole group: one joint covariance over the group's nodes,
        one Bayes-tree query instead of one per pair. A pair's value then depends on its
        group, not on which pairs are asked first: graphs in the same state given the same
        groups give the same floats. The blocks equal the per-pair query's to about 1e-12
        relative, not to the bit. ``twins``, graphs in this same state (``state_key``),
        share the plan and what it computes until each one's next update. Planned at the
        start of a step: what was cached before is dropped; with ``keep``, later in the step:
        what is planned and cached stays, and the groups must hold only new pairs."""
        planned = dict(self._planned) if keep else {}
        for group in groups:
            olds = tuple(sorted({i for i, _ in group}))
            for i, j in group:
                if j != group[0][1] or i >= j or (keep and (i, j) in self._planned):
                    raise ValueError(f"a group shares its newer node j, kept: new pairs; {group}")
                planned[(i, j)] = olds
        relatives = self._relatives if keep else {}
        for graph in (self, *twins):
            if graph.state_key != self.state_key:
                raise ValueError("twins must be in the same state (state_key)")
            graph._planned, graph._relatives = planned, relatives

    def planned(self, i: int, j: int) -> bool:
        """Whether T_i_j's prior is planned in a group (``plan_relatives``) until an update."""
        return (i, j) in self._planned

    def _fill(self, olds: Sequence[int], j: int) -> None:
        """Cache T_i_j's mean and covariance for every i in ``olds`` (ascending, < j) from one
        joint covariance (a lone pair's is its 6x6 joint), the Jacobians in one compiled
        pass (``relative_priors``: gtsam's Pose2 arithmetic to a few ulps)."""
        keys = gtsam.KeyVector([*olds, j])
        joint = np.asarray(self._isam.jointMarginalCovariance(keys).fullMatrix())
        means, covariances = group_priors(self._poses[list(olds)], self._poses[j], joint)
        for n, i in enumerate(olds):
            self._relatives[(i, j)] = (means[n], covariances[n])

    def copy(self) -> PoseGraph:
        """An independent deep copy: updating one never changes the other."""
        twin = PoseGraph.__new__(PoseGraph)
        twin._isam = gtsam.ISAM2(self._isam)
        twin._count, twin._fresh = self._count, self._fresh
        twin._estimate = self._estimate.copy()
        twin._marginals = self._marginals.copy()
        twin._stale_since = self._stale_since
        twin._relatives = dict(self._relatives)  # values are never handed out, only copies
        twin._planned = dict(self._planned)
        twin._table = self._table.copy()
        twin.state_key = self.state_key
        return twin


def _digest(previous: bytes, constraints: Sequence[Constraint] = (), start: bytes = b"") -> bytes:
    """The state key after ``previous``'s updates and one more, adding ``constraints`` (or
    the first pose's bytes, ``start``): every graph built by the same updates from the same
    start has the same key (and, GTSAM being deterministic, the same floats)."""
    digest = hashlib.blake2b(previous, digest_size=16)
    digest.update(start)
    for c in constraints:
        digest.update(c.field_bytes)
    return digest.digest()

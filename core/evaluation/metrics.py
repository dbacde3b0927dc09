"""The evaluation of DESIGN.md (paper section 5), computed from a snapshot and ground truth.

- ``topology_mass``: summed weight of particles whose topology is consistent with ground
  truth: every true revisit is joined by a loop edge and no edge joins far-apart places.
- ``ate_rmse_m``: absolute trajectory error of the top particle's nodes after the best
  rigid alignment (Umeyama in SE2), each node compared at its reference scan
  (``core.evaluation.ground_truth``).
- ``loop_closures``: the top particle's accepted loop closures (metric, semantic) and how
  many disagree with the reference (``core.evaluation.loop_checks``).
- ``semantic_accuracy``: per region type, the mean cosine similarity between the one-hot
  true label and the distributions of nodes language contributed to; Table 3's figures per
  true region and per place, with the paper's wrong-map rule, are in ``core.evaluation.regions``.
- ``mean_path_length_m`` / ``true_mean_path_length_m``: shortest paths between 1,000
  random node pairs, through the estimated topology and through the true one (Table 4).
- ``relation_error``: Kümmerle et al. 2009 on logs with Freiburg relations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.evaluation.ground_truth import GroundTruth
from core.mapping.snapshot import ParticleSnapshot, Snapshot
from core.se2 import between, compose, wrap_angle

REVISIT_RADIUS_M = 3.0
EDGE_ERROR_M = 2.0
EDGE_ERROR_RAD = math.radians(20.0)
PATH_PAIRS = 1000


@dataclass(frozen=True)
class RevisitEvent:
    """A later stretch of nodes that returns near earlier nodes: any edge between them counts."""

    later: tuple[int, ...]
    earlier: frozenset[int]


def true_revisits(
    true_xy: np.ndarray,
    matchable: np.ndarray,
    min_gap: int,
    radius_m: float = REVISIT_RADIUS_M,
    merge_gap: int = 5,
) -> list[RevisitEvent]:
    """Revisits among nodes whose local maps can be matched, grouped into events.

    A node revisits when it is within ``radius_m`` of a node at least ``min_gap`` nodes
    older. Revisiting nodes at most ``merge_gap`` nodes apart are one event: one return.
    """
    distances = np.linalg.norm(true_xy[:, None] - true_xy[None, :], axis=2)
    events: list[RevisitEvent] = []
    for b in range(len(true_xy)):
        near = np.flatnonzero(
            (distances[b, : max(b - min_gap, 0)] <= radius_m) & matchable[: max(b - min_gap, 0)]
        )
        if not matchable[b] or near.size == 0:
            continue
        if events and events[-1].later[-1] >= b - merge_gap:
            last = events[-1]
            events[-1] = RevisitEvent(last.later + (b,), last.earlier | set(near.tolist()))
        else:
            events.append(RevisitEvent((b,), frozenset(near.tolist())))
    return events


def false_edge(
    particle: ParticleSnapshot,
    truth: GroundTruth,
    i: int,
    j: int,
    pairs: dict[tuple[int, int], np.ndarray | None] | None = None,
) -> bool:
    """An edge between places too far apart to share structure (the local maps' reach), or
    one that holds the two nodes more than 2 m / 20 deg from their true relative pose.
    ``pairs`` keeps the truth's side by (i, j) for the other particles with the edge: the
    true relative pose, None when too far apart."""
    if pairs is not None and (i, j) in pairs:
        T_true = pairs[i, j]
    else:
        far = np.linalg.norm(truth.node_xy[i] - truth.node_xy[j]) > truth.reach_m
        T_true = None if far else between(truth.node_poses[i], truth.node_poses[j])
        if pairs is not None:
            pairs[i, j] = T_true
    if T_true is None:
        return True
    poses = particle.nodes
    error = between(T_true, between(np.array(poses[i].pose), np.array(poses[j].pose)))
    return math.hypot(error[0], error[1]) > EDGE_ERROR_M or abs(error[2]) > EDGE_ERROR_RAD


def consistent(
    particle: ParticleSnapshot,
    truth: GroundTruth,
    events: list[RevisitEvent],
    min_gap: int,
    pairs: dict[tuple[int, int], np.ndarray | None] | None = None,
) -> bool:
    """Every revisit event closed by a loop edge, and no false edge (``pairs``: as
    ``false_edge``'s).

    An event is closed by any loop edge from one of its later nodes (or their neighbours in
    time) to an earlier node of the same place (within twice the revisit radius).
    """
    loops = [(e.i, e.j) for e in particle.edges if e.kind != "temporal"]
    if any(false_edge(particle, truth, i, j, pairs) for i, j in loops):
        return False
    return all(closed(event, loops, truth.node_xy, min_gap) for event in events)


def closed(
    event: RevisitEvent, loops: list[tuple[int, int]], true_xy: np.ndarray, min_gap: int
) -> bool:
    """Whether a loop edge from the event's later nodes (or their neighbours in time) reaches
    an earlier node of the same place (see ``consistent``)."""
    later = {b + d for b in event.later for d in range(-2, 3)}
    for i, j in loops:
        if (
            j in later
            and j - i > min_gap
            and np.linalg.norm(true_xy[i] - true_xy[j]) <= 2 * REVISIT_RADIUS_M
        ):
            return True
    return False


def topology_mass(snapshot: Snapshot, truth: GroundTruth, min_gap: int) -> float:
    events = true_revisits(truth.node_xy, truth.matchable, min_gap)
    answers: dict[tuple, bool] = {}  # consistent's, by all it reads: loop edges and poses
    # the truth's side of each loop edge, shared by the particles with it
    pairs: dict[tuple[int, int], np.ndarray | None] = {}
    mass = 0.0
    for p in snapshot.particles:
        loops = (e for e in p.edges if e.kind != "temporal")
        key = tuple((e.i, e.j, p.nodes[e.i].pose, p.nodes[e.j].pose) for e in loops)
        if key not in answers:  # copies of a particle ask once
            answers[key] = consistent(p, truth, events, min_gap, pairs)
        mass += p.weight if answers[key] else 0.0
    return min(float(mass), 1.0)  # normalized weights can sum to 1 + 1e-16


def rigid_alignment(source_xy: np.ndarray, target_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (2, 2) and translation (2,) minimizing |R source + t - target| (Umeyama,
    no scale), for matched point sets of shape (n, 2); identity for fewer than 2 points."""
    if len(source_xy) < 2:
        return np.eye(2), np.zeros(2)
    mu_s, mu_t = source_xy.mean(axis=0), target_xy.mean(axis=0)
    u, _, vt = np.linalg.svd((target_xy - mu_t).T @ (source_xy - mu_s))
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    rotation = u @ np.diag([1.0, d]) @ vt
    return rotation, mu_t - rotation @ mu_s


def path_in_estimate(
    path_xy: np.ndarray, true_node_xy: np.ndarray, estimated_node_xy: np.ndarray
) -> np.ndarray:
    """A true path (m, 2) moved onto an estimate by the rigid alignment of the true node
    positions onto the estimated ones; empty when there is nothing to align."""
    if len(path_xy) < 2 or len(true_node_xy) < 2:
        return np.zeros((0, 2))
    rotation, translation = rigid_alignment(true_node_xy, estimated_node_xy)
    return path_xy @ rotation.T + translation


def ate_rmse(estimated_xy: np.ndarray, true_xy: np.ndarray) -> float:
    """RMSE after the rigid 2D alignment minimizing it (Umeyama without scale)."""
    rotation, translation = rigid_alignment(estimated_xy, true_xy)
    aligned = estimated_xy @ rotation.T + translation
    return float(np.sqrt(np.mean(np.sum((aligned - true_xy) ** 2, axis=1))))


def semantic_accuracy(
    particle: ParticleSnapshot, truth: GroundTruth, vocabulary: tuple[str, ...]
) -> dict[str, float]:
    """Per region type: mean cosine(one-hot true label, node distribution) over labelled nodes."""
    scores: dict[str, list[float]] = {}
    for node, region in zip(particle.nodes, truth.node_regions):
        probabilities = np.array([node.labels.get(label, 0.0) for label in vocabulary])
        if region is None or not node.informative:
            continue
        true_label = truth.canonical_label(region)
        value = probabilities[vocabulary.index(true_label)] if true_label in vocabulary else 0.0
        scores.setdefault(region.type, []).append(float(value / np.linalg.norm(probabilities)))
    return {kind: float(np.mean(values)) for kind, values in sorted(scores.items())}


def all_pairs_path_lengths(xy: np.ndarray, edges: list[tuple[int, int]]) -> np.ndarray:
    """Shortest path lengths through a graph with Euclidean edge lengths (Floyd–Warshall)."""
    n = len(xy)
    lengths = np.full((n, n), np.inf)
    np.fill_diagonal(lengths, 0.0)
    for i, j in edges:
        lengths[i, j] = lengths[j, i] = min(lengths[i, j], float(np.linalg.norm(xy[i] - xy[j])))
    for k in range(n):
        np.minimum(lengths, lengths[:, k, None] + lengths[None, k, :], out=lengths)
    return lengths


def mean_path_lengths(
    particle: ParticleSnapshot, truth: GroundTruth, min_gap: int, seed: int = 0
) -> tuple[float, float]:
    """Mean shortest path over random node pairs: estimated topology, true topology."""
    n = len(particle.nodes)
    rng = np.random.default_rng(seed)
    pairs = rng.integers(0, n, size=(PATH_PAIRS, 2))
    estimated = all_pairs_path_lengths(
        particle.poses()[:, :2], [(e.i, e.j) for e in particle.edges]
    )
    true_edges = [(k, k + 1) for k in range(n - 1)]
    for event in true_revisits(truth.node_xy, np.ones(n, dtype=bool), min_gap):
        true_edges += [
            (b, a)
            for b in event.later
            for a in event.earlier
            if np.linalg.norm(truth.node_xy[a] - truth.node_xy[b]) <= REVISIT_RADIUS_M
        ]
    true = all_pairs_path_lengths(truth.node_xy, true_edges)
    return (
        float(np.mean(estimated[pairs[:, 0], pairs[:, 1]])),
        float(np.mean(true[pairs[:, 0], pairs[:, 1]])),
    )


def relation_error(
    robot_poses_at: dict[float, np.ndarray], relations: list[tuple[float, float, np.ndarray]]
) -> dict[str, float]:
    """Kümmerle et al. 2009: |trans| and |rot| of (estimated relation ⊖ true relation)."""
    trans, rot = [], []
    for t1, t2, true_relation in relations:
        if t1 in robot_poses_at and t2 in robot_poses_at:
            estimated = between(robot_poses_at[t1], robot_poses_at[t2])
            error = between(true_relation, estimated)
            trans.append(math.hypot(error[0], error[1]))
            rot.append(abs(math.degrees(wrap_angle(error[2]))))
    if not trans:
        return {}
    return {
        "trans_mean_m": float(np.mean(trans)),
        "trans_std_m": float(np.std(trans)),
        "rot_mean_deg": float(np.mean(rot)),
        "rot_std_deg": float(np.std(rot)),
        "relations_used": len(trans),
    }


def reference_scan_poses(T_world_nodes: np.ndarray, truth: GroundTruth) -> np.ndarray:
    """Estimated poses (n, 3) of each node's reference scan: T_world_node ∘ T_node_reference."""
    return np.array(
        [compose(T, T_node) for T, T_node in zip(T_world_nodes, truth.T_node_reference)]
    ).reshape(-1, 3)


def reference_ate_rmse(T_world_nodes: np.ndarray, truth: GroundTruth) -> float:
    """ATE RMSE (m) of the referenced nodes, each at its reference scan, rigidly aligned."""
    estimated = reference_scan_poses(T_world_nodes, truth)[truth.referenced]
    return ate_rmse(estimated[:, :2], truth.reference_poses[truth.referenced, :2])

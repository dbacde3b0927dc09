"""An immutable picture of the whole particle set: what viewers, exports and metrics read.

Per particle: normalized weight, nodes (id, time, mean pose, 3x3 covariance in the node's
frame, label distribution), edges (i, j, kind) and queued descriptions; plus the top
particle and the topology groups (particles with identical edge sets, with summed weight).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from core.mapping.particles import Particle, normalized_weights


@dataclass(frozen=True)
class NodeSnapshot:
    id: int
    t: float
    pose: tuple[float, float, float]
    covariance: tuple[tuple[float, ...], ...]
    labels: dict[str, float]
    label_counts: dict[str, float]

    @property
    def informative(self) -> bool:
        """Language contributed to this node (its distribution is not the prior)."""
        return any(count > 0 for count in self.label_counts.values())


@dataclass(frozen=True)
class EdgeSnapshot:
    i: int
    j: int
    kind: str


@dataclass(frozen=True)
class ParticleSnapshot:
    index: int
    weight: float
    nodes: tuple[NodeSnapshot, ...]
    edges: tuple[EdgeSnapshot, ...]
    queued: tuple[str, ...] = ()

    def poses(self) -> np.ndarray:
        """Mean node poses, shape (n, 3)."""
        return np.array([node.pose for node in self.nodes]).reshape(-1, 3)

    def most_likely_labels(self) -> list[str | None]:
        """Per node the likeliest label, or None while its distribution is uniform."""
        return [
            max(node.labels, key=node.labels.__getitem__) if node.informative else None
            for node in self.nodes
        ]


@dataclass(frozen=True)
class TopologyGroup:
    particles: tuple[int, ...]
    mass: float
    edge_count: int


@dataclass(frozen=True)
class Snapshot:
    node_count: int
    vocabulary: tuple[str, ...]
    particles: tuple[ParticleSnapshot, ...]
    top_particle: int  # the heaviest particle of the heaviest topology group
    topology_groups: tuple[TopologyGroup, ...]

    @property
    def top(self) -> ParticleSnapshot:
        return self.particles[self.top_particle]

    def to_dict(self) -> dict:
        """Plain JSON-ready data (tuples become lists in JSON): ``dataclasses.asdict``'s
        result, built field by field (asdict's generic copy took 4.1 s at 100 particles)."""
        return {
            "node_count": self.node_count,
            "vocabulary": self.vocabulary,
            "particles": tuple(_particle_dict(p) for p in self.particles),
            "top_particle": self.top_particle,
            "topology_groups": tuple(asdict(group) for group in self.topology_groups),
        }


def _particle_dict(particle: ParticleSnapshot) -> dict:
    return {
        "index": particle.index,
        "weight": particle.weight,
        "nodes": tuple(
            {  # the tuples are immutable and shared; the dicts are the caller's own
                "id": node.id,
                "t": node.t,
                "pose": node.pose,
                "covariance": node.covariance,
                "labels": dict(node.labels),
                "label_counts": dict(node.label_counts),
            }
            for node in particle.nodes
        ),
        "edges": tuple({"i": e.i, "j": e.j, "kind": e.kind} for e in particle.edges),
        "queued": particle.queued,
    }


_SharedNodes = dict[tuple, tuple[NodeSnapshot, ...]]


def _shared_node_snapshots(
    particle: Particle,
    times: list[float],
    vocabulary: tuple[str, ...],
    with_covariance: bool,
    shared: _SharedNodes,
) -> tuple[NodeSnapshot, ...]:
    """One tuple per pose graph object and label counts: copies of a particle share their
    graph (``share_particle_work``), and a graph object reads the same poses and
    marginals for each (a state key would not do: copies' marginal caches may differ)."""
    evidence = particle.labels.evidence(len(vocabulary))
    key = (id(particle.pose_graph), particle.labels.alpha0, evidence.shape, evidence.tobytes())
    if key not in shared:
        shared[key] = _node_snapshots(particle, times, vocabulary, with_covariance, evidence)
    return shared[key]


def _node_snapshots(
    particle: Particle,
    times: list[float],
    vocabulary: tuple[str, ...],
    with_covariance: bool,
    evidence: np.ndarray,
) -> tuple[NodeSnapshot, ...]:
    poses = particle.pose_graph.poses()
    distributions = particle.labels.distributions(len(vocabulary))
    covariances = (
        particle.pose_graph.current_marginals()
        if with_covariance
        else np.full((len(poses), 3, 3), np.nan)
    )
    nodes = []
    for k, (pose, covariance) in enumerate(zip(poses, covariances)):
        nodes.append(
            NodeSnapshot(
                id=k,
                t=times[k],
                pose=(float(pose[0]), float(pose[1]), float(pose[2])),
                covariance=tuple(tuple(float(v) for v in row) for row in covariance),
                labels={label: float(p) for label, p in zip(vocabulary, distributions[k])},
                label_counts={label: float(c) for label, c in zip(vocabulary, evidence[k]) if c},
            )
        )
    return tuple(nodes)


def take_snapshot(
    particles: list[Particle],
    times: list[float],
    vocabulary: tuple[str, ...],
    with_covariance: bool = True,
) -> Snapshot:
    """Freeze the particle set; covariances are every node's marginal now (the cache unchanged)."""
    weights = normalized_weights(np.array([p.log_weight for p in particles]))
    shared: _SharedNodes = {}
    snapshots = tuple(
        ParticleSnapshot(
            index=i,
            weight=float(weights[i]),
            nodes=_shared_node_snapshots(p, times, vocabulary, with_covariance, shared),
            edges=tuple(EdgeSnapshot(e.i, e.j, e.kind) for e in p.edges),
            queued=tuple(str(item) for item in p.queue),
        )
        for i, p in enumerate(particles)
    )
    groups: dict[frozenset, list[int]] = {}
    for i, particle in enumerate(particles):
        groups.setdefault(particle.topology_key(), []).append(i)
    topology = sorted(
        (
            TopologyGroup(tuple(members), float(weights[members].sum()), len(key))
            for key, members in groups.items()
        ),
        key=lambda g: -g.mass,
    )
    heaviest = topology[0].particles if topology else (0,)
    top = max(heaviest, key=lambda i: (weights[i], -i))
    return Snapshot(
        node_count=len(times),
        vocabulary=vocabulary,
        particles=snapshots,
        top_particle=int(top),
        topology_groups=tuple(topology),
    )

"""What one engine step gathers over all particles: the pairs whose priors are computed
together, each pair proposed once, the measurement set z_t, and what each particle's
accepted edges write.

Priors of loop-closure candidates (``PoseGraph.relative``) come from joint covariances over
groups of pairs. A graph's groups are drawn from the candidates of every particle whose
graph is in the same state, so that they depend on the state and the step only: a graph
shared by several particles and its deep copies group alike (sharing work between copies
changes no float), and the copies compute each group once.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from core.mapping.loop_closure import Measurement
from core.mapping.particles import Particle
from core.mapping.pose_graph import PoseGraph
from core.mapping.proposals import Candidate

# older nodes per joint covariance, at most: a joint's cost grows with its keys (campus_large,
# 83 nodes: about 0.7 ms for 16 older nodes, 4.6 ms for 74, 0.3 ms for one pair)
PRIOR_GROUP_NODES = 16


def prior_groups(candidates: Iterable[Candidate], size: int) -> list[list[tuple[int, int]]]:
    """Every candidate pair (old, new) once, grouped by new node and, within one, in runs of
    at most ``size`` consecutive older nodes in ascending order."""
    return pair_groups(((c.old, c.new) for c in candidates), size)


def pair_groups(pairs: Iterable[tuple[int, int]], size: int) -> list[list[tuple[int, int]]]:
    """``prior_groups`` of pairs (old, new)."""
    olds: dict[int, set[int]] = {}
    for old, new in pairs:
        olds.setdefault(new, set()).add(old)
    groups = []
    for new in sorted(olds):
        ordered = sorted(olds[new])
        for start in range(0, len(ordered), size):
            groups.append([(old, new) for old in ordered[start : start + size]])
    return groups


def plan_priors(particles: Sequence[Particle], candidates: Sequence[list[Candidate]]) -> None:
    """Plan the priors at this node: the particles whose graphs are in one state (one
    ``state_key``: one shared graph, or deep copies that agree) group the pairs of all
    their candidates, computed once for all of those graphs."""
    for members, graphs in _states(particles):
        groups = prior_groups([c for k in members for c in candidates[k]], PRIOR_GROUP_NODES)
        graphs[0].plan_relatives(groups, graphs[1:])


def plan_weights(particles: Sequence[Particle], measurements: Sequence[Measurement]) -> None:
    """Plan the priors the weights ask for (every pair of z_t, in every state) that a
    state's own candidates did not plan: grouped as those were, one joint covariance per
    group instead of one per pair. The groups depend on the state and the step only."""
    pairs = [(m.candidate.old, m.candidate.new) for m in measurements]
    for _, graphs in _states(particles):
        fresh = [(i, j) for i, j in pairs if not graphs[0].planned(i, j)]
        graphs[0].plan_relatives(pair_groups(fresh, PRIOR_GROUP_NODES), graphs[1:], keep=True)


def _states(particles: Sequence[Particle]) -> list[tuple[list[int], list[PoseGraph]]]:
    """Per graph state, in order of first holder: its particles and its distinct graphs."""
    states: dict[bytes, list[int]] = {}
    for k, particle in enumerate(particles):
        states.setdefault(particle.pose_graph.state_key, []).append(k)
    return [
        (members, list({id(g): g for g in (particles[k].pose_graph for k in members)}.values()))
        for members in states.values()
    ]


def one_per_pair(candidates: Iterable[Candidate]) -> list[Candidate]:
    """A particle's candidates with each pair (new, old) once, the first drawn kept: a
    distance draw and a semantic draw of one pair are one scan match, one measurement; two
    edges for it would count its evidence twice in the pose graph and in the labels."""
    seen: set[tuple[int, int]] = set()
    kept = []
    for c in candidates:
        if (c.new, c.old) not in seen:
            seen.add((c.new, c.old))
            kept.append(c)
    return kept


def edge_key(measurements: list[Measurement]) -> tuple:
    """What a particle's accepted edges write to its pose graph, as a hashable key."""
    return tuple(
        (m.candidate.old, m.candidate.new, m.T_old_new.tobytes(), m.covariance_ref.tobytes())
        for m in measurements
    )


def distinct(proposed: list[list[Measurement]]) -> list[Measurement]:
    """The measurement set z_t: every accepted edge of any particle, best score per pair."""
    best: dict[tuple[int, int], Measurement] = {}
    for measurements in proposed:
        for m in measurements:
            key = (m.candidate.old, m.candidate.new)
            if key not in best or m.score > best[key].score:
                best[key] = m
    return [best[key] for key in sorted(best)]

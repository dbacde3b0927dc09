"""Every particle's loop-closure candidates of one node, verified together.

Particles that propose the same pair (old, new) search different regions: each its own
prior plus a few sigmas of its own relative-pose distribution. Searched one by one, a pair
proposed by eight particle graphs costs eight wide searches, and those (nearly all misses)
make a node's worst case. Here each pair's regions are searched once, over their hull:

* Every region is put on one lattice, the matcher's grid anchored at the origin of the old
  node's frame (translations k * resolution, headings k * angular step), instead of a grid
  anchored at each particle's prior. A region's best pose is then the best lattice pose
  inside it, and the hull's best pose is the best of every region that contains it (a
  maximum over a subset that holds the argmax; ties go to the lowest (angle, row, col),
  in the same order in the hull and in the region).
* Wide regions are searched coarse to fine: the coarse lattice's best pose seeds a fine
  search around it. A region that contains the hull's coarse best takes the hull's answer,
  as its own search would have given it. A region that does not gets its own search: its
  best lies elsewhere and scores lower, and rejecting it outright would make a particle's
  verdict depend on what other particles proposed. If the hull's best is a miss, every
  region's best is one.
* The hull is searched only when it is no larger (in lattice poses) than the regions
  together; otherwise each region alone. Searches are cached by pair and lattice region.

Distinct pairs still add up where the pose uncertainty is wide (a long corridor before the
loop closes: every particle draws other old nodes, each a 12 m search that misses). A
node runs at most ``budget`` searches (``loop_closure.SEARCHES_PER_NODE``), pair by pair:
those deferred at the last node first, then the likeliest (the candidates' proposal
probability). The pairs left over are deferred to the particles' next node (their priors
then read from the graphs as they are), and dropped if they must wait a second time: the
particles draw new candidates at every node, so a backlog would only age.

Verification draws no random numbers: gathering candidates from all particles before
verifying any leaves the filter's random sequence as it was.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from core.mapping.local_maps import LocalMap
from core.mapping.scan_matching import MatchResult
from core.mapping.search_lattice import Box, Lattice

if TYPE_CHECKING:
    from core.mapping.loop_closure import LoopClosureVerifier, Measurement, Request
    from core.mapping.nodes import Node
    from core.mapping.pose_graph import PoseGraph
    from core.mapping.proposals import Candidate


class Searched(NamedTuple):
    """A box's match result, the lattice pose that decided it (the coarse best of a wide
    search, else the grid best) and that pose's score."""

    result: MatchResult
    seed: np.ndarray
    seed_score: float


class Verdicts(NamedTuple):
    """Per proposal (graph, candidates): the measurements its candidates gave, and those
    the node's search budget left for the next node."""

    measurements: list[list[Measurement]]
    deferred: list[list[Candidate]]


def verify_all(
    verifier: LoopClosureVerifier,
    proposals: Sequence[tuple[PoseGraph, Sequence[Candidate]]],
    nodes: list[Node],
    budget: int | None = None,
    waited: Collection[Candidate] = (),
) -> Verdicts:
    """Per (graph, candidates) of ``proposals``, the measurements its candidates give, in
    their order; each (graph, candidate) verified once, each pair's regions together.
    ``budget``: the searches to run at most, pair by pair (a started pair is finished):
    pairs that ``waited`` (deferred at the last node) first, then the likeliest; the
    rest are deferred, their priors not even computed."""
    pairs: dict[tuple[int, int], dict[tuple[PoseGraph, Candidate], None]] = {}
    for graph, candidates in proposals:
        for c in candidates:
            pairs.setdefault((c.old, c.new), {})[graph, c] = None

    def priority(asks: dict[tuple[PoseGraph, Candidate], None]) -> tuple[bool, float]:
        candidates = [c for _, c in asks]
        return not any(c in waited for c in candidates), -max(c.probability for c in candidates)

    verdicts: dict[tuple[PoseGraph, Candidate], Measurement | None] = {}
    late: set[tuple[PoseGraph, Candidate]] = set()
    spent = verifier.matches_run
    for pair, asks in sorted(pairs.items(), key=lambda item: priority(item[1])):
        if budget is not None and verifier.matches_run - spent >= budget:
            late.update(asks)
            continue
        requests = [r for graph, c in asks if (r := verifier.request(c, graph, nodes))]
        found = search_pair(verifier, pair, requests, nodes)
        verdicts.update({(r.graph, r.candidate): verifier.accept(r, f, nodes) for r, f in found})
    return Verdicts(
        [
            [m for c in candidates if (m := verdicts.get((graph, c))) is not None]
            for graph, candidates in proposals
        ],
        [[c for c in candidates if (graph, c) in late] for graph, candidates in proposals],
    )


def search_pair(
    verifier: LoopClosureVerifier,
    pair: tuple[int, int],
    requests: Sequence[Request],
    nodes: list[Node],
) -> list[tuple[Request, MatchResult]]:
    """Every request of one pair with its match result: one search per hull where it pays
    (wide and narrow regions apart: they are searched differently)."""
    maps = verifier.submaps(nodes, *pair)
    found: list[tuple[Request, MatchResult]] = []
    for wide in (True, False):
        members = [r for r in requests if verifier.is_wide(r) == wide]
        if not members:
            continue
        settings = verifier.coarse.config if wide else verifier.matcher.config
        lattice = Lattice.of(settings, maps[1], float(members[0].centre[2]))
        boxes = [lattice.box(r.centre, r.half) for r in members]
        found += zip(members, _search_group(verifier, pair, maps, lattice, boxes, wide))
    return found


def _key(pair: tuple[int, int], lattice: Lattice, box: Box, wide: bool) -> tuple:
    return (*pair, wide, lattice.resolution_m, lattice.step_rad, box)


def _search_group(
    verifier: LoopClosureVerifier,
    pair: tuple[int, int],
    maps: tuple[LocalMap, LocalMap],
    lattice: Lattice,
    boxes: list[Box],
    wide: bool,
) -> list[MatchResult]:
    distinct = list(dict.fromkeys(boxes))
    hull = Box.hull(distinct)
    if len(distinct) == 1 or hull.volume(lattice) > sum(b.volume(lattice) for b in distinct):
        return [search_box(verifier, pair, maps, lattice, box, wide)[0] for box in boxes]
    found, seed, seed_score = search_box(verifier, pair, maps, lattice, hull, wide)
    settings = verifier.settings
    floor = min(settings.min_score, settings.coarse_reject_score) if wide else settings.min_score
    if seed_score < floor:
        return [found] * len(boxes)  # no region's best (coarse) pose reaches a match
    return [
        found
        if box.contains(seed, lattice)
        else search_box(verifier, pair, maps, lattice, box, wide)[0]
        for box in boxes
    ]


def search_box(
    verifier: LoopClosureVerifier,
    pair: tuple[int, int],
    maps: tuple[LocalMap, LocalMap],
    lattice: Lattice,
    box: Box,
    wide: bool,
) -> Searched:
    """A lattice region's search, once per pair and region (the verifier's cache); a match
    that may be accepted is polished between cells."""
    key = _key(pair, lattice, box, wide)
    if key not in verifier.searches:
        prior, window = box.window(lattice)
        searched = _search(verifier, maps, prior, window, wide)
        if searched.result.score >= verifier.settings.min_score:
            refined = verifier.matcher.refine(*maps, searched.result)
            searched = searched._replace(result=refined)
        verifier.searches[key] = searched
        verifier.matches_run += 1
    return verifier.searches[key]


def _search(
    verifier: LoopClosureVerifier,
    maps: tuple[LocalMap, LocalMap],
    prior: np.ndarray,
    window: tuple[float, float, float],
    wide: bool,
) -> Searched:
    """Wide windows: a coarse grid first (a clear miss stops there), then the fine grid
    around its best pose."""
    settings = verifier.settings
    if not wide:
        found = verifier.matcher.match(*maps, prior, window)
        return Searched(found, found.pose, found.score)
    # the coarse pose only seeds the fine search: no covariance, unless it is the answer
    coarse = verifier.coarse.match(*maps, prior, window, with_covariance=False)
    if coarse.score < settings.coarse_reject_score:
        if coarse.score < settings.min_score:
            return Searched(coarse, coarse.pose, coarse.score)  # a miss: only its score
        return Searched(verifier.coarse.match(*maps, prior, window), coarse.pose, coarse.score)
    step = 2 * settings.coarse_resolution_m
    fine = (step, step, max(2 * coarse.angular_step_rad, 0.02))
    return Searched(verifier.matcher.match(*maps, coarse.pose, fine), coarse.pose, coarse.score)


def measurement_set(proposed: list[list[Measurement]]) -> list[Measurement]:
    """The measurement set z_t: every accepted edge of any particle, best score per pair."""
    best: dict[tuple[int, int], Measurement] = {}
    for measurements in proposed:
        for m in measurements:
            key = (m.candidate.old, m.candidate.new)
            if key not in best or m.score > best[key].score:
                best[key] = m
    return [best[key] for key in sorted(best)]

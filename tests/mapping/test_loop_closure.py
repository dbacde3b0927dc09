"""Verifying proposed edges: the Mahalanobis gate and the free-space check against aliasing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.config import MatcherSettings
from core.mapping.local_maps import LocalMap
from core.mapping.loop_closure import LoopClosureVerifier, to_reference, to_tangent
from core.mapping.map_consistency import seen_space, violation_share
from core.mapping.nodes import Node
from core.mapping.pose_graph import Constraint, PoseGraph
from core.mapping.proposals import Candidate
from core.mapping.recent_memo import RecentMemo
from core.mapping.scan_matching import MatchResult, ScanMatcher
from core.se2 import between


def corridor_points(doors_every_m: float = 4.0, half_length_m: float = 10.0) -> np.ndarray:
    """A 2.4 m wide corridor along x with a 1 m doorway in its left wall every few metres."""
    x = np.arange(-half_length_m, half_length_m, 0.05)
    in_door = np.abs((x + doors_every_m / 2) % doors_every_m - doors_every_m / 2) < 0.5
    left = np.column_stack([x[~in_door], np.full((~in_door).sum(), 1.2)])
    right = np.column_stack([x, np.full(len(x), -1.2)])
    return np.vstack([left, right])


def node(node_id: int, points: np.ndarray, pose=(0.0, 0.0, 0.0)) -> Node:
    """A node with its local map and its pose on the front end's trajectory."""
    return Node(
        id=node_id,
        t=float(node_id),
        t_due=float(node_id),
        T_odom_node=np.array(pose, dtype=float),
        local_map=LocalMap(points),
    )


class AliasedMatcher(ScanMatcher):
    """Answers every search with the alias one door (4 m) from the prior, scoring well."""

    def match(self, reference, query, prior, window, **options) -> MatchResult:
        pose = np.asarray(prior, dtype=float) + [4.0, 0.0, 0.0]
        return MatchResult(pose, 0.9, np.diag([0.01, 0.01, 1e-4]), 1, True, 0.01)

    def with_covariance(self, reference, query, result) -> MatchResult:
        return result  # the alias's covariance is already the answer's

    def refine(self, reference, query, result) -> MatchResult:
        return result  # the alias is this matcher's answer, not a grid optimum to polish


def graph_with(prior: np.ndarray, sigma_m: float) -> PoseGraph:
    graph = PoseGraph(np.zeros(3))
    graph.add_node(Constraint(0, 1, prior, np.diag([sigma_m**2, sigma_m**2, 0.01**2])))
    return graph


def test_gate_rejects_an_alias_the_pose_distribution_rules_out() -> None:
    points = corridor_points()
    nodes = [node(0, points), node(1, points)]
    verifier = LoopClosureVerifier(AliasedMatcher(), MatcherSettings(), gate=16.27)
    candidate = Candidate(new=1, old=0, kind="semantic", probability=1.0)
    assert verifier.verify(candidate, graph_with(np.zeros(3), 0.3), nodes) is None
    # with metres of uncertainty the same alias is plausible, and (free space agreeing,
    # as it does in a corridor of identical doors) it is accepted
    accepted = verifier.verify(candidate, graph_with(np.zeros(3), 3.0), nodes)
    assert accepted is not None and accepted.T_old_new[0] == pytest.approx(4.0)
    assert accepted.mahalanobis2 < 16.27


def test_real_matcher_finds_the_true_offset_inside_its_window() -> None:
    world = corridor_points(half_length_m=14.0)
    reference = world[np.abs(world[:, 0]) < 12.0]
    query = world[np.abs(world[:, 0] - 1.0) < 8.0] - [1.0, 0.0]  # the node 1 m further on
    # the node 1 m on, as the front end placed it (loop closures match submaps built on it)
    nodes = [node(0, reference), node(1, query, (1.0, 0.0, 0.0))]
    matcher = ScanMatcher(MatcherSettings(max_query_points=1000, min_score=0.5))
    verifier = LoopClosureVerifier(matcher, MatcherSettings(), gate=16.27)
    candidate = Candidate(new=1, old=0, kind="metric", probability=0.5)
    measured = verifier.verify(candidate, graph_with(np.array([1.3, 0.1, 0.0]), 0.3), nodes)
    assert measured is not None
    np.testing.assert_allclose(measured.T_old_new, [1.0, 0.0, 0.0], atol=0.06)


def test_free_space_check_flags_a_wrong_alignment() -> None:
    room = np.vstack(
        [np.column_stack([np.arange(-4, 4, 0.05), np.full(160, y)]) for y in (-3, 3)]
        + [np.column_stack([np.full(120, x), np.arange(-3, 3, 0.05)]) for x in (-4, 4)]
    )
    a = b = LocalMap(room)
    spaces = seen_space(a), seen_space(b)
    assert violation_share(*spaces, a, b, np.zeros(3), 0.3) < 0.01
    assert violation_share(*spaces, a, b, np.array([1.5, 1.0, 0.3]), 0.3) > 0.2


def test_seen_spaces_are_kept_for_the_newest_nodes_only_and_recomputed_alike() -> None:
    points = corridor_points()
    nodes = [node(k, points + [0.3 * k, 0.0]) for k in range(4)]
    offset = np.array([0.3, 0.9, 0.2])  # off: some of each map in the other's free space
    unbounded = LoopClosureVerifier(ScanMatcher(MatcherSettings()), MatcherSettings(), 16.27)
    expected = [unbounded.violations(nodes[k], nodes[k + 1], offset) for k in range(3)]
    bounded = LoopClosureVerifier(ScanMatcher(MatcherSettings()), MatcherSettings(), 16.27)
    bounded._seen = RecentMemo(1)  # each pair evicts the other's space while it is read
    assert min(expected) > 0.0
    assert [bounded.violations(nodes[k], nodes[k + 1], offset) for k in range(3)] == expected
    assert len(bounded._seen) == 1
    assert len(unbounded._seen) == 4


def test_covariance_frames_round_trip() -> None:
    covariance = np.array([[0.5, 0.1, 0.01], [0.1, 0.2, 0.0], [0.01, 0.0, 0.05]])
    np.testing.assert_allclose(
        to_tangent(to_reference(covariance, 0.7), 0.7), covariance, atol=1e-15
    )
    rotated = to_reference(np.diag([4.0, 1.0, 0.1]), math.pi / 2)
    np.testing.assert_allclose(rotated, np.diag([1.0, 4.0, 0.1]), atol=1e-12)


def chained_graph(nodes: list[Node], sigma_m: float = 0.2, sigma_rad: float = 0.05) -> PoseGraph:
    graph = PoseGraph(nodes[0].T_odom_node)
    for previous, node in zip(nodes, nodes[1:]):
        step = between(previous.T_odom_node, node.T_odom_node)
        graph.add_node(
            Constraint(previous.id, node.id, step, np.diag([sigma_m**2, sigma_m**2, sigma_rad**2]))
        )
    return graph


def test_submaps_close_across_a_turn_where_single_node_maps_overlap_too_little(
    aces_nodes: list[Node],
) -> None:
    assert len(aces_nodes) >= 5
    old, new = aces_nodes[0], aces_nodes[4]  # before and after the turn
    candidate = Candidate(new=new.id, old=old.id, kind="metric", probability=1.0)
    found = {}
    for span in (0, 1):
        settings = MatcherSettings()
        verifier = LoopClosureVerifier(ScanMatcher(settings), settings, 16.27, span)
        found[span] = verifier.verify(candidate, chained_graph(aces_nodes), aces_nodes)
        # the submaps are the nodes' maps joined with their neighbours' (the new node: the
        # one before it), each placed where the front end put it
        sizes = (
            len(verifier._submap(aces_nodes, 0, True)),
            len(verifier._submap(aces_nodes, 4, False)),
        )
        assert (sizes > (len(old.local_map), len(new.local_map))) == (span == 1) or span == 0
    # node 0's own map shares too little with node 4's to reach min_score; with the walls
    # its neighbours saw, the match is accepted, where the front end put the two nodes
    assert found[0] is None
    assert found[1] is not None and found[1].score >= MatcherSettings().min_score
    front_end_step = between(old.T_odom_node, new.T_odom_node)
    offset = between(front_end_step, found[1].T_old_new)
    assert math.hypot(offset[0], offset[1]) < 0.1 and abs(offset[2]) < math.radians(2.0)


def test_a_candidate_beyond_the_widest_window_is_rejected_before_its_covariance(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    settings = MatcherSettings()
    reach = settings.max_loop_length_m + settings.loop_window_max_m  # widest metric window
    points = corridor_points()
    asked: list[tuple[int, int]] = []
    relative = PoseGraph.relative
    monkeypatch.setattr(
        PoseGraph, "relative", lambda g, i, j: asked.append((i, j)) or relative(g, i, j)
    )
    verifier = LoopClosureVerifier(ScanMatcher(settings), settings, gate=16.27)
    candidate = Candidate(new=1, old=0, kind="metric", probability=1.0)
    far = graph_with(np.array([reach + 0.5, 0.0, 0.0]), 0.3)
    assert verifier.verify(candidate, far, [node(0, points), node(1, points)]) is None
    assert asked == []  # search_region would be None for any covariance: none computed
    near = graph_with(np.array([reach - 0.5, 0.0, 0.0]), 30.0)
    verifier.verify(candidate, near, [node(0, points), node(1, points)])
    assert asked == [(0, 1)]  # the widest window could still meet the reach box

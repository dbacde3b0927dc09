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
from core.mapping.scan_matching import MatchResult, ScanMatcher


def corridor_points(doors_every_m: float = 4.0, half_length_m: float = 10.0) -> np.ndarray:
    """A 2.4 m wide corridor along x with a 1 m doorway in its left wall every few metres."""
    x = np.arange(-half_length_m, half_length_m, 0.05)
    in_door = np.abs((x + doors_every_m / 2) % doors_every_m - doors_every_m / 2) < 0.5
    left = np.column_stack([x[~in_door], np.full((~in_door).sum(), 1.2)])
    right = np.column_stack([x, np.full(len(x), -1.2)])
    return np.vstack([left, right])


def node(node_id: int, points: np.ndarray) -> Node:
    return Node(
        id=node_id,
        t=float(node_id),
        t_due=float(node_id),
        T_odom_node=np.zeros(3),
        local_map=LocalMap(points),
    )


class AliasedMatcher(ScanMatcher):
    """Answers every search with the alias one door (4 m) from the prior, scoring well."""

    def match(self, reference, query, prior, window) -> MatchResult:
        pose = np.asarray(prior, dtype=float) + [4.0, 0.0, 0.0]
        return MatchResult(pose, 0.9, np.diag([0.01, 0.01, 1e-4]), 1, True, 0.01)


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
    nodes = [node(0, reference), node(1, query)]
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


def test_covariance_frames_round_trip() -> None:
    covariance = np.array([[0.5, 0.1, 0.01], [0.1, 0.2, 0.0], [0.01, 0.0, 0.05]])
    np.testing.assert_allclose(
        to_tangent(to_reference(covariance, 0.7), 0.7), covariance, atol=1e-15
    )
    rotated = to_reference(np.diag([4.0, 1.0, 0.1]), math.pi / 2)
    np.testing.assert_allclose(rotated, np.diag([1.0, 4.0, 0.1]), atol=1e-12)

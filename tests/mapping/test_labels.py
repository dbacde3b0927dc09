"""The semantic layer: Dirichlet updates against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from core.mapping.labels import NodeLabels, Vocabulary, cosine_similarity


def test_vocabulary_grows_and_keeps_order() -> None:
    vocabulary = Vocabulary()
    assert [vocabulary.index(w) for w in ["gym", "hallway", "gym", "lab"]] == [0, 1, 0, 2]
    assert vocabulary.labels == ("gym", "hallway", "lab") and vocabulary.find("kitchen") is None


def test_prior_is_uniform_and_egocentric_update_matches_hand_values() -> None:
    labels = NodeLabels()
    for _ in range(3):
        labels.add_node()
    np.testing.assert_allclose(labels.distributions(3), np.full((3, 3), 1 / 3))
    labels.observe(1, 0, 1.0)  # "this is the gym" at node 1: alpha = [1.2, 0.2, 0.2]
    np.testing.assert_allclose(labels.alphas(3)[1], [1.2, 0.2, 0.2])
    np.testing.assert_allclose(labels.distributions(3)[1], [0.75, 0.125, 0.125])
    assert labels.informative().tolist() == [False, True, False]


def test_new_label_widens_every_node() -> None:
    labels = NodeLabels()
    labels.add_node()
    labels.observe(0, 0, 1.0)
    labels.add_node()
    labels.observe(1, 4, 2.0)  # the fifth label heard
    alphas = labels.alphas(5)
    np.testing.assert_allclose(alphas, [[1.2, 0.2, 0.2, 0.2, 0.2], [0.2, 0.2, 0.2, 0.2, 2.2]])


def test_propagation_along_a_new_edge_uses_half() -> None:
    labels = NodeLabels()
    for _ in range(3):
        labels.add_node()
    labels.observe(0, 1, 1.0)
    labels.propagate(0, 2)
    np.testing.assert_allclose(labels.alphas(2)[2], [0.2, 0.7])
    labels.propagate(2, 1)  # node 2's label was propagated, not heard: nothing flows on
    np.testing.assert_allclose(labels.alphas(2)[1], [0.2, 0.2])
    # distribution of node 2: [0.2, 0.7] / 0.9
    assert labels.distributions(2)[2, 1] == pytest.approx(0.7 / 0.9)


def test_propagation_records_each_flow_and_skips_what_the_edge_does_not_carry() -> None:
    labels = NodeLabels()
    for _ in range(3):
        labels.add_node()
    labels.observe(0, 1, 1.0)
    labels.propagate(0, 1, 0.5, carries=lambda source, target, label: target != 2)
    labels.propagate(0, 2, 0.5, carries=lambda source, target, label: target != 2)
    np.testing.assert_allclose(labels.evidence(2)[:, 1], [1.0, 0.5, 0.0])
    assert labels.carried(0, 1) == ((1, 0.5),)
    twin = labels.copy()
    labels.propagate(0, 2, 0.5)
    assert labels.carried(0, 1) == ((1, 0.5), (2, 0.5))
    assert twin.carried(0, 1) == ((1, 0.5),)  # the copy keeps its own record
    labels.forget_direct(0, 1)
    assert labels.carried(0, 1) == () and labels.directly_observed(0) == frozenset()


def test_allocentric_update_adds_likelihoods() -> None:
    labels = NodeLabels()
    for _ in range(3):
        labels.add_node()
    labels.observe_many(0, np.array([0.1, 0.6, 0.3]))
    np.testing.assert_allclose(labels.alphas(1)[:, 0], [0.3, 0.8, 0.5])
    assert labels.directly_observed(1) == frozenset()


def test_copy_is_independent() -> None:
    labels = NodeLabels()
    labels.add_node()
    twin = labels.copy()
    twin.observe(0, 0, 1.0)
    assert labels.alphas(1)[0, 0] == pytest.approx(0.2) and labels.directly_observed(0) == set()


def test_cosine_similarity() -> None:
    p = np.array([0.75, 0.125, 0.125])
    q = np.array([[0.75, 0.125, 0.125], [0.125, 0.75, 0.125], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(
        cosine_similarity(p, q), [1.0, (0.09375 * 2 + 0.015625) / (0.75**2 + 2 * 0.125**2), 0.0]
    )


def test_heard_masks_follow_what_was_heard_directly_in_each_copy() -> None:
    labels = NodeLabels()
    for _ in range(4):
        labels.add_node()
    labels.observe(1, 0, 1.0)
    labels.observe(2, 1, 0.5, direct=False)  # propagated: not heard there
    assert labels.heard().tolist() == [False, True, False, False]
    assert labels.heard(0).tolist() == [False, True, False, False]
    assert not labels.heard(1).any()
    twin = labels.copy()
    twin.observe(3, 1, 1.0)
    twin.add_node()
    assert twin.heard(1).tolist() == [False, False, False, True, False]
    assert labels.heard(1).tolist() == [False, False, False, False]  # the original is unchanged
    twin.forget_direct(1, 0)
    assert twin.heard().tolist() == [False, False, False, True, False]
    assert labels.heard(0).tolist() == [False, True, False, False]
    before = labels.heard(0)
    labels.add_node()  # a cached mask grows by a node that heard nothing
    assert labels.heard(0).tolist() == [*before.tolist(), False]
    labels.observe(4, 0, 1.0)
    assert labels.heard(0).tolist() == [False, True, False, False, True]

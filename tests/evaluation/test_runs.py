"""The three runs (semantic, labels only, baseline) and Table 3's accuracy per region and per
place with its wrong-map rule, on a real sample tour whose guide speaks allocentrically."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core.config import MODES, EngineConfig
from core.errors import ConfigError
from core.evaluation.ground_truth import GroundTruth
from core.evaluation.regions import MISPLACED_M, inaccurate_regions, region_accuracy, region_scores
from core.evaluation.replay import ReplayResult, replay
from core.mapping.snapshot import NodeSnapshot, ParticleSnapshot
from core.tours.samples import resolve_tour


@pytest.fixture(scope="module")
def runs() -> dict[str, ReplayResult]:
    config = EngineConfig(particles=3)
    path = resolve_tour("stata_floor1_allocentric")
    return {mode: replay(path, config.for_mode(mode), name="allocentric") for mode in MODES}


def test_each_mode_reads_back_from_its_recorded_config() -> None:
    semantic = EngineConfig(particles=3)
    assert [semantic.for_mode(mode).mode for mode in MODES] == list(MODES)
    labels = semantic.for_labels_only()
    assert (labels.proposals.semantic, labels.labels.allocentric) == (False, True)
    for mode in MODES:
        recorded = semantic.for_mode(mode).model_dump()
        assert recorded["mode"] == mode
        assert EngineConfig.model_validate(recorded) == semantic.for_mode(mode)
    # written before labels.allocentric existed: the switch follows the recorded mode
    old = semantic.for_baseline().model_dump()
    del old["labels"]["allocentric"]
    assert EngineConfig.model_validate(old).mode == "baseline"
    # unset, allocentric grounding follows the proposals switch (the baseline as before)
    assert EngineConfig(proposals={"semantic": False}).mode == "baseline"
    with pytest.raises(ConfigError, match="needs labels.allocentric"):
        EngineConfig(labels={"allocentric": False})
    with pytest.raises(ConfigError, match="mode 'labels' disagrees"):
        EngineConfig(mode="labels")
    with pytest.raises(ConfigError, match="none of semantic, labels, baseline"):
        semantic.for_mode("egocentric")


def test_labels_only_grounds_language_on_the_baselines_map(runs: dict) -> None:
    labels, baseline, semantic = runs["labels"], runs["baseline"], runs["semantic"]
    # no language-proposed edges: the same particles, edges and poses as the baseline
    assert labels.snapshot.top.edges == baseline.snapshot.top.edges
    np.testing.assert_array_equal(labels.snapshot.top.poses(), baseline.snapshot.top.poses())
    assert not any(e.kind == "semantic" for e in labels.snapshot.top.edges)
    assert any(e.kind == "semantic" for e in semantic.snapshot.top.edges)
    # ... but the description "The gym is down the hallway" lands in its labels
    assert labels.metrics["allocentric"]["applied"] == 1
    assert "allocentric" not in baseline.metrics
    assert labels.to_dict()["mode"] == "labels"
    evidence = [n.label_counts.get("gym", 0.0) for n in labels.snapshot.top.nodes]
    base = [n.label_counts.get("gym", 0.0) for n in baseline.snapshot.top.nodes]
    assert sum(evidence) > sum(base)


def test_wrong_map_rule_scores_a_drifted_map_uniform(runs: dict) -> None:
    baseline, semantic = runs["baseline"].metrics, runs["semantic"].metrics
    assert baseline["ate_rmse_m"] > 3 * MISPLACED_M  # the baseline misses the loops
    uniform = 1 / np.sqrt(len(runs["baseline"].snapshot.vocabulary))
    accuracy = baseline["region_accuracy"]
    assert accuracy["inaccurate"] >= 1
    wrong = [s for s in _scores(runs["baseline"]) if s.inaccurate is not None]
    assert all(s.all_nodes_score == pytest.approx(uniform) for s in wrong)
    assert all(s.score is None or s.score == pytest.approx(uniform) for s in wrong)
    assert all(c == pytest.approx(uniform) for s in wrong for c in s.place_scores)
    assert any(s.place_scores for s in wrong)
    # per place, the node-level figure with the rule: below it where the rule struck
    nodes = baseline["semantic_accuracy"]
    assert any(accuracy["places"][k] < nodes[k] - 1e-9 for k in accuracy["places"])
    # the semantic map closes its loops: none of its regions is scored uniform
    assert semantic["region_accuracy"]["inaccurate"] == 0
    assert semantic["region_accuracy"]["region"]["gym"] > 0.8
    # ... so per place it is the node-level figure
    places = semantic["region_accuracy"]["places"]
    assert places == pytest.approx(semantic["semantic_accuracy"]) and places


def test_a_correct_copy_lowers_the_places_mean_and_raises_all_nodes(runs: dict) -> None:
    """A node of a labelled region that gains a weaker correct label than its region's
    labelled nodes hold (a loop closure's copy, Δα 0.5) lowers the mean over labelled
    nodes, per place, and raises the all-nodes figure, where it scored as the prior."""
    result = runs["semantic"]
    top, truth, vocabulary = result.snapshot.top, result.truth, result.snapshot.vocabulary
    gap, settings = result.config.proposals.min_node_gap, result.config.labels
    counts = np.full(len(vocabulary), settings.alpha0)
    counts[0] += settings.propagated_delta  # the true label's column, whichever it is
    copy_cosine = counts[0] / np.linalg.norm(counts)
    before = {s.region: s for s in region_scores(top, truth, vocabulary, gap)}
    target = max(
        (
            s
            for s in before.values()
            if s.inaccurate is None and s.nodes > s.labelled and s.place_scores
            if np.mean(s.place_scores) > copy_cosine
        ),
        key=lambda s: (s.labelled, s.region),
    )
    members = sorted(_members(truth, target.region))
    bare = next(k for k in members if not top.nodes[k].informative)
    true = truth.canonical_label(truth.node_regions[bare])
    alpha = {label: settings.alpha0 for label in vocabulary}
    alpha[true] += settings.propagated_delta
    copy = dataclasses.replace(
        top.nodes[bare],
        labels={label: a / sum(alpha.values()) for label, a in alpha.items()},
        label_counts={true: settings.propagated_delta},
    )
    after = {
        s.region: s for s in region_scores(_with_nodes(top, {bare: copy}), truth, vocabulary, gap)
    }[target.region]
    assert after.labelled == target.labelled + 1
    assert any(c == pytest.approx(copy_cosine) for c in after.place_scores)
    assert np.mean(after.place_scores) < np.mean(target.place_scores)
    assert after.all_nodes_score > target.all_nodes_score


def test_a_region_moved_beyond_the_threshold_is_misplaced(runs: dict) -> None:
    result = runs["semantic"]
    top, truth = result.snapshot.top, result.truth
    # a small region: moving it hardly moves the whole map's alignment
    region = min((s for s in _scores(result) if s.nodes >= 3), key=lambda s: (s.nodes, s.region))
    members = _members(truth, region.region)
    for shift, expected in ((2 * MISPLACED_M, "misplaced"), (MISPLACED_M / 10, None)):
        moved = _with_nodes(
            top,
            {
                k: dataclasses.replace(n, pose=_shifted(n.pose, shift))
                for k, n in _items(top, members)
            },
        )
        wrong = inaccurate_regions(moved, truth, result.config.proposals.min_node_gap)
        assert wrong.get(region.region) == expected


def test_a_revisit_left_open_duplicates_its_region(runs: dict) -> None:
    result = runs["semantic"]
    top, truth = result.snapshot.top, result.truth
    unclosed = dataclasses.replace(top, edges=tuple(e for e in top.edges if e.kind == "temporal"))
    wrong = inaccurate_regions(unclosed, truth, result.config.proposals.min_node_gap)
    assert "duplicated" in wrong.values()
    assert (
        "duplicated"
        not in inaccurate_regions(top, truth, result.config.proposals.min_node_gap).values()
    )


def test_unlabelled_nodes_count_against_a_region_only_over_all_nodes(runs: dict) -> None:
    result = runs["semantic"]
    top, truth, vocabulary = result.snapshot.top, result.truth, result.snapshot.vocabulary
    scores = {s.region: s for s in _scores(result)}
    target = max(scores.values(), key=lambda s: (s.labelled, s.region))
    members = [
        k for k, r in enumerate(truth.node_regions) if r is not None and r.id == target.region
    ]
    labelled = [k for k in members if top.nodes[k].informative]
    # the paper's figure: the cosine of the region's mean distribution over labelled nodes
    mean = np.mean([[top.nodes[k].labels[v] for v in vocabulary] for k in labelled], axis=0)
    column = vocabulary.index(truth.canonical_label(truth.node_regions[members[0]]))
    assert target.score == pytest.approx(mean[column] / np.linalg.norm(mean))
    # forget the language at all but one labelled node: only the all-nodes figure falls
    keep = labelled[0]
    uniform = {label: 1 / len(vocabulary) for label in vocabulary}
    forgotten = _with_nodes(
        top,
        {
            k: dataclasses.replace(top.nodes[k], labels=uniform, label_counts={})
            for k in labelled
            if k != keep
        },
    )
    after = {
        s.region: s
        for s in region_scores(forgotten, truth, vocabulary, result.config.proposals.min_node_gap)
    }[target.region]
    assert after.labelled == 1 < target.labelled
    assert after.all_nodes_score < target.all_nodes_score
    node = top.nodes[keep]
    assert after.score == pytest.approx(
        node.labels[vocabulary[column]] / np.linalg.norm(list(node.labels.values()))
    )
    summary = region_accuracy(list(scores.values()))
    assert summary["regions"] == len(scores) and set(summary["region"]) <= set(summary["all_nodes"])


def _scores(result: ReplayResult) -> list:
    return region_scores(
        result.snapshot.top,
        result.truth,
        result.snapshot.vocabulary,
        result.config.proposals.min_node_gap,
    )


def _members(truth: GroundTruth, region: str) -> set[int]:
    return {k for k, r in enumerate(truth.node_regions) if r is not None and r.id == region}


def _items(top: ParticleSnapshot, members: set[int]) -> list[tuple[int, NodeSnapshot]]:
    return [(k, top.nodes[k]) for k in sorted(members)]


def _with_nodes(top: ParticleSnapshot, replaced: dict[int, NodeSnapshot]) -> ParticleSnapshot:
    nodes = tuple(replaced.get(k, node) for k, node in enumerate(top.nodes))
    return dataclasses.replace(top, nodes=nodes)


def _shifted(pose: tuple[float, float, float], metres: float) -> tuple[float, float, float]:
    return (pose[0] + metres, pose[1], pose[2])

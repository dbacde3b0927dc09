"""The bench report's language sections: Table 3 (semantic accuracy) three ways, and the
allocentric descriptions, for the three runs side by side.

The runs (``core.config.MODES``): *baseline* (egocentric labels only, no language-proposed
edges: paper 5.1.1), *labels only* (all language into the labels, allocentric grounding
included, no language-proposed edges: paper 6.2) and *semantic* (language labels the map
and proposes edges). Labels only against baseline measures allocentric labels; semantic
against labels only measures language-proposed edges.
"""

from __future__ import annotations

from app.bench.paper import PAPER_ACCURACY
from app.bench.tables import RUN_NAMES, RUNS, pm, table


def accuracy_section(tours: dict) -> list[str]:
    """Table 3 per true region and per place (wrong-map rule applied) beside the paper's,
    then the node-level and all-nodes figures, and how many regions each run's map got
    wrong."""
    paper_rows, other_rows, wrong_rows = [], [], []
    for tour, block in tours.items():
        regions = {mode: _metrics(block, mode).get("region_accuracy", {}) for mode in RUNS}
        nodes = {mode: _metrics(block, mode).get("semantic_accuracy", {}) for mode in RUNS}
        paper = PAPER_ACCURACY.get(tour, {})
        for kind in sorted({k for mode in RUNS for k in regions[mode].get("all_nodes", {})}):
            base, sg = paper.get(kind, (None, None))
            paper_rows.append(
                [
                    tour,
                    kind,
                    *(pm(regions[mode].get("region", {}).get(kind), 100, 0) for mode in RUNS),
                    *(pm(regions[mode].get("places", {}).get(kind), 100, 0) for mode in RUNS),
                    "–" if base is None else f"{base}%",
                    "–" if sg is None else f"{sg}%",
                ]
            )
            other_rows.append(
                [
                    tour,
                    kind,
                    *(pm(nodes[mode].get(kind), 100, 0) for mode in RUNS),
                    *(pm(regions[mode].get("all_nodes", {}).get(kind), 100, 0) for mode in RUNS),
                ]
            )
        if any(regions.values()):
            wrong_rows.append([tour, *(_wrong(regions[mode]) for mode in RUNS)])
    names = [RUN_NAMES[mode] for mode in RUNS]
    return [
        "## Table 3: semantic accuracy per region type (%)",
        "",
        "The paper's measure (5.8): over the regions language contributed to, the cosine "
        "similarity of the one-hot true label and the region's label distribution, averaged "
        "per type, two ways. *Per region*: a true region (a polygon of the tour's region "
        "map) that language contributed to (a node in it has label evidence), its label "
        "distribution the mean of those nodes' distributions. *Per place*: each node "
        "language contributed to, as the paper's own regions are its places (3.1: \"a set "
        'of places, regions in the environment a fixed distance apart"; 6: its fixed '
        'segmentation has "multiple regions being used to model the same area"), so this '
        "is the figure to set beside the paper's columns. The wrong-map rule, in both: a "
        "region the map got significantly wrong scores as a uniform multinomial (1/√K for K "
        "labels), and so does each of its nodes: its nodes, after the map's rigid alignment "
        "onto the truth, lie a median of more than 3 m from their true places (the radius "
        "within which the metrics count two nodes as one place), or a true revisit into it "
        "was never closed (the map holds it twice). Both are means over labelled nodes, so "
        "a correct label copied along a loop closure (Δα 0.5, weaker than the heard 1.0) "
        "can lower them; the all-nodes figure below rises then. Paper values where the tour "
        "mirrors a paper dataset and the type exists there; the paper's SG is our semantic "
        "run.",
        "",
        *table(
            [
                "tour",
                "type",
                *(f"per region {n}" for n in names),
                *(f"per place {n}" for n in names),
                "paper baseline",
                "paper SG",
            ],
            paper_rows,
        ),
        "",
        "Regions scored uniform by the wrong-map rule (misplaced + duplicated, of the regions "
        "the robot visited):",
        "",
        *table(["tour", *names], wrong_rows),
        "",
        "The same runs measured two other ways: per node (the mean cosine over the nodes "
        "language contributed to, without the wrong-map rule: the earlier figure of this "
        "report) and over all nodes of each true region (an unlabelled node scores as the "
        "prior, so a region the map leaves mostly unlabelled counts against it; wrong-map "
        "rule applied), averaged over the regions of each type. The per-place figure above "
        "is the one comparable to the paper's.",
        "",
        *table(
            ["tour", "type", *(f"per node {n}" for n in names), *(f"all nodes {n}" for n in names)],
            other_rows,
        ),
        "",
    ]


def _metrics(block: dict, mode: str) -> dict:
    return block.get(mode, {}).get("metrics", {})


def _wrong(accuracy: dict) -> str:
    if not accuracy:
        return "–"
    return (
        f"{accuracy['misplaced']['mean']:.1f} + {accuracy['duplicated']['mean']:.1f} "
        f"of {accuracy['regions']['mean']:.0f}"
    )


GROUNDING_KEYS = (
    "descriptions",
    "applied",
    "correct",
    "anticipatory",
    "anticipatory_applied_after_visit",
    "applied_early",
    "never_visited",
    "never_visited_delta",
    "mean_share_in_meant_region",
)


def grounding_section(tours: dict) -> list[str]:
    """Counts over the allocentric descriptions, for the runs that ground them."""
    rows = [
        [
            tour,
            RUN_NAMES[mode],
            *(
                pm(_metrics(block, mode)["allocentric"].get(key), digits=2)
                for key in GROUNDING_KEYS
            ),
        ]
        for tour, block in tours.items()
        for mode in ("labels", "semantic")
        if "allocentric" in _metrics(block, mode)
    ]
    return [
        "## Allocentric descriptions (labels-only and semantic runs)",
        "",
        "Per tour, counts over the top particle's allocentric descriptions (see "
        "`replay --out` groundings): applied at all, likeliest figure node in the region "
        "the guide meant, anticipatory ones, those applied only once the meant region had "
        "a node, those applied before it had one, descriptions of regions the robot never "
        "reached and the total Δα they wrote (0: left queued), and the mean share of Δα "
        "written into the meant region. The baseline does not ground them.",
        "",
        *table(
            [
                "tour",
                "run",
                "descriptions",
                "applied",
                "correct region",
                "anticipatory",
                "applied after visit",
                "applied early",
                "never visited",
                "never visited Δα",
                "share in meant region",
            ],
            rows,
        ),
        "",
    ]


def descriptions_section(runs: list[dict]) -> list[str]:
    """Seed 0's allocentric descriptions one by one, in the runs that ground them: where
    each was said and applied, where the guide meant and where it landed."""
    rows = []
    for run in sorted((r for r in runs if r["seed"] == 0), key=lambda r: r["tour"]):
        for mode in ("labels", "semantic"):
            for entry in run.get(mode, {}).get("groundings", []):
                if "meant_region" in entry:
                    rows.append([run["tour"], RUN_NAMES[mode], *_description_row(entry)])
    if not rows:
        return []
    return [
        "### Each description (seed 0)",
        "",
        "Node numbers are the order of the map's nodes; *first reached*: the robot's first "
        "node in the meant region (never: it did not go there); *early*: applied before "
        "that; *Δα*: the total label update written for the figure, and its share in the "
        "meant region.",
        "",
        *table(
            [
                "tour",
                "run",
                "description",
                "said at",
                "meant",
                "first reached",
                "applied at",
                "likeliest figure in",
                "correct",
                "early",
                "Δα (share in meant)",
            ],
            rows,
        ),
        "",
    ]


def _description_row(entry: dict) -> list[str]:
    first = entry["meant_region_first_node"]
    applied = entry["applied_at_node"] is not None
    return [
        entry["text"],
        str(entry["said_at_node"]),
        entry["meant_region"],
        "never" if first is None else str(first),
        str(entry["applied_at_node"]) if applied else "waiting",
        str(entry.get("figure_region")) if applied else "–",
        ("yes" if entry["correct"] else "**no**") if applied else "–",
        ("**yes**" if entry["early"] else "no") if applied else "–",
        f"{entry['total_delta']:.2f} ({entry['share_in_meant_region']:.0%})" if applied else "–",
    ]

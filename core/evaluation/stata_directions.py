"""Grounding human route directions on the real Stata floor-1 map (Kollar et al. 2010's task).

Nobody in this project wrote these words: 15 subjects each wrote directions between pairs of
hand-drawn regions ("R19 to R2"), annotated into SDCs (``core.language.stata_corpus``).

**Task.** A follower starts at the start region (its node nearest the polygon's middle)
and reads the direction's SDCs in order. An SDC is *groundable* when its landmark phrase
names an object tagged on the map (``landmark_object``: the most specific tag any word of
the phrase names, "the large print of windmills" → windmill, "a hanging concrete
staircase" → stair). For each groundable SDC the follower moves to one node, the figure;
the others (verbs alone, "turn left", landmarks the map does not tag) are skipped. The
direction succeeds when the final node lies within ``SUCCESS_M`` of the goal region's
polygon, the criterion of Kollar et al. (HRI 2010); "in region" counts ending inside it.

**Landmarks.** Every node at an object with the landmark's name is a candidate, weighted
by exp(-path distance / ``LANDMARK_SCALE_M``) from the follower, as the engine weighs
landmarks (``core.mapping.allocentric``).

**Followers.**
- *G³*: for an SDC whose relation the model has (``canonical_relation``: past, through,
  down, across, near, beyond, ...), the figure likelihood of every node (eq. 19, the shipped
  weights), not the landmark itself and within ``FIGURE_REACH_M``; the best node (ties
  within 1e-3: the nearest by path). Other relations ("to", "until", "at") go to the
  likeliest landmark.
- *distance only*: every SDC goes to the likeliest landmark (the nearest instance).
- *stay*: never moves (how far start and goal are apart).
The heading is the direction of the follower's last move; at the start, toward the first
landmark (a reader faces the way the directions point).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from core.evaluation.stata_floor import FloorMap
from core.language import lexicon
from core.language.grounding import LANDMARK_SCALE_M, GroundingModel
from core.language.grounding_graph import shortest_path_tree
from core.language.stata_corpus import AnnotatedSDC
from core.mapping.allocentric import FIGURE_REACH_M

SUCCESS_M = 10.0
_TIE = 1e-3
# words people use for what the map's tags name (tag names are the map's own words)
_SYNONYMS = {
    "staircase": "stair",
    "stairs": "stair",
    "stairway": "stair",
    "stairwell": "stair",
    "steps": "stair",
    "column": "pillar",
    "columns": "pillar",
    "doorway": "door",
    "doorways": "door",
    "entrance": "door",
    "entryway": "door",
    "entryways": "door",
    "tv": "television",
    "couch": "sofa",
    "bulletin": "bulletinboard",
    "cafeteria": "cafe",
    "vending": "sodamachine",
}


@dataclass(frozen=True)
class Step:
    """One groundable SDC: the map object its landmark names and its canonical relation."""

    landmark_object: str
    relation: str | None  # None: a relation the model has no factor for ("to", "at", ...)


@dataclass(frozen=True)
class Direction:
    subject: int
    start: str
    goal: str
    steps: tuple[Step, ...]


@dataclass(frozen=True)
class FollowerScore:
    name: str
    success: float  # share of directions ending within SUCCESS_M of the goal region
    in_goal_region: float
    median_final_m: float  # distance from the final node to the goal region


@dataclass(frozen=True)
class DirectionsScores:
    directions: int  # floor-1 directions whose start and goal regions are on the map
    groundable_sdcs: int
    model_sdcs: int  # groundable SDCs with a relation the model has a factor for
    relations: tuple[tuple[str, int], ...]
    followers: tuple[FollowerScore, ...]
    differing: int  # directions where G³ and distance only end at different nodes


Chooser = Callable[[FloorMap, int, float | None, Step], int]


def landmark_object(phrase: str, floor: FloorMap) -> str | None:
    """The map object a landmark phrase names: of the objects its words name, the one with
    the fewest instances on the map (the most specific), or None."""
    named = []
    for word in re.findall(r"[a-z0-9&]+", phrase.lower()):
        for form in (word, _SYNONYMS.get(word, ""), _singular(word)):
            if form in floor.objects:
                named.append(form)
                break
    return min(named, key=lambda name: len(floor.objects[name]), default=None)


def _singular(word: str) -> str:
    if word.endswith("ies"):
        return word[:-3] + "y"
    return word[:-1] if word.endswith("s") else word


def read_directions(sdcs: list[AnnotatedSDC], floor: FloorMap) -> list[Direction]:
    """The floor's directions (one per subject and route), their groundable SDCs in order."""
    groups: dict[tuple[str, int, str], list[AnnotatedSDC]] = {}
    for sdc in sdcs:
        if f"Floor {floor.floor} " in sdc.source:
            groups.setdefault((sdc.source, sdc.subject, sdc.route), []).append(sdc)
    directions = []
    for (_, subject, route), group in groups.items():
        start, _, goal = route.partition(" to ")
        if start not in floor.regions or goal not in floor.regions:
            continue
        group.sort(key=_position)
        steps = []
        for sdc in group:
            name = landmark_object(sdc.landmark, floor)
            if name is not None:
                steps.append(Step(name, lexicon.canonical_relation(sdc.relation.lower())))
        directions.append(Direction(subject, start, goal, tuple(steps)))
    return directions


def _position(sdc: AnnotatedSDC) -> int:
    spans = (sdc.verb_span, sdc.relation_span, sdc.landmark_span, sdc.figure_span)
    return min((a for a, b in spans if b > a), default=0)


def _landmarks(floor: FloorMap, robot_dist_m: np.ndarray, step: Step) -> np.ndarray:
    p = np.zeros(floor.graph.n_nodes)
    nodes = np.array(floor.objects[step.landmark_object])
    p[nodes] = np.exp(-np.nan_to_num(robot_dist_m[nodes], posinf=1e6) / LANDMARK_SCALE_M)
    return p


def distance_only(floor: FloorMap, robot: int, heading: float | None, step: Step) -> int:
    """The likeliest landmark: the nearest instance by path."""
    return int(np.argmax(_landmarks(floor, shortest_path_tree(floor.graph, robot).dist_m, step)))


def g3_follower(model: GroundingModel) -> Chooser:
    """The chooser that grounds an SDC's figure with the G³ model (see the module text)."""

    def choose(floor: FloorMap, robot: int, heading: float | None, step: Step) -> int:
        dist = shortest_path_tree(floor.graph, robot).dist_m
        p_l = _landmarks(floor, dist, step)
        landmark = int(np.argmax(p_l))
        if step.relation is None or step.relation not in model.weights or p_l.sum() <= 0:
            return landmark
        if heading is None:
            heading = _direction(floor, robot, landmark)
        likelihood = model.figure_likelihoods(step.relation, floor.graph, robot, heading, p_l)
        likelihood = likelihood * (1.0 - p_l / p_l.max())
        gaps = np.linalg.norm(floor.graph.xy_m - floor.graph.xy_m[robot], axis=1)
        likelihood[gaps > FIGURE_REACH_M] = 0.0
        likelihood[robot] = 0.0
        if likelihood.max() <= 0.0:
            return landmark
        best = np.flatnonzero(likelihood >= likelihood.max() - _TIE)
        return int(best[np.argmin(dist[best])])

    return choose


def _direction(floor: FloorMap, a: int, b: int) -> float:
    dx, dy = floor.graph.xy_m[b] - floor.graph.xy_m[a]
    return math.atan2(dy, dx)


def follow(floor: FloorMap, direction: Direction, choose: Chooser | None) -> int:
    """The node a follower ends at (``choose`` None: it stays at the start)."""
    robot, heading = floor.region_node(direction.start), None
    if choose is None:
        return robot
    for step in direction.steps:
        if heading is None:
            first = _landmarks(floor, shortest_path_tree(floor.graph, robot).dist_m, step)
            heading = _direction(floor, robot, int(np.argmax(first)))
        figure = choose(floor, robot, heading, step)
        if figure != robot:
            heading, robot = _direction(floor, robot, figure), figure
    return robot


def evaluate_directions(
    sdcs: list[AnnotatedSDC], floor: FloorMap, model: GroundingModel
) -> DirectionsScores:
    """The three followers' scores over the floor's directions."""
    directions = read_directions(sdcs, floor)
    followers: dict[str, Chooser | None] = {
        "G3": g3_follower(model),
        "distance only": distance_only,
        "stay": None,
    }
    ends = {name: [follow(floor, d, c) for d in directions] for name, c in followers.items()}
    steps = [s for d in directions for s in d.steps]
    known = [s.relation for s in steps if s.relation is not None and s.relation in model.weights]
    relations = sorted({r: known.count(r) for r in known}.items(), key=lambda kv: -kv[1])
    return DirectionsScores(
        directions=len(directions),
        groundable_sdcs=len(steps),
        model_sdcs=len(known),
        relations=tuple(relations),
        followers=tuple(_score(floor, directions, name, ends[name]) for name in followers),
        differing=sum(a != b for a, b in zip(ends["G3"], ends["distance only"])),
    )


def _score(
    floor: FloorMap, directions: list[Direction], name: str, ends: list[int]
) -> FollowerScore:
    gaps = np.array([floor.region_distance_m(e, d.goal) for e, d in zip(ends, directions)])
    inside = [floor.node_region[e] == d.goal for e, d in zip(ends, directions)]
    return FollowerScore(
        name=name,
        success=float(np.mean(gaps <= SUCCESS_M)) if len(gaps) else float("nan"),
        in_goal_region=float(np.mean(inside)) if inside else float("nan"),
        median_final_m=float(np.median(gaps)) if len(gaps) else float("nan"),
    )

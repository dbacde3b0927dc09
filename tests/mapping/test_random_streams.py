"""The filter's random streams: one per use, read alike whatever the mode (common random
numbers), so that a seed's semantic and labels-only runs differ by what their modes do."""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from core.config import EngineConfig
from core.mapping.engine import Engine
from core.mapping.random_streams import RandomStreams
from core.tours.io import TourReader
from core.tours.samples import resolve_tour

STREAMS = tuple(f.name for f in fields(RandomStreams))  # distance, semantic, resampling


class Recorded:
    """A generator that keeps a copy of every array of uniforms it hands out."""

    def __init__(self, draws: np.random.Generator) -> None:
        self.draws, self.seen = draws, []

    def random(self, size=None):
        values = self.draws.random(size)
        self.seen.append(np.array(values, dtype=float, ndmin=1))
        return values


def _draws(mode: str) -> tuple[Engine, dict[str, list[np.ndarray]]]:
    with TourReader(resolve_tour("stata_floor1")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=4, seed=7).for_mode(mode))
        streams = engine.random
        recorded = {name: Recorded(getattr(streams, name)) for name in STREAMS}
        engine.random = RandomStreams(**recorded)  # type: ignore[arg-type]
        for message in reader:
            engine.feed(message)
        engine.finish()
    return engine, {name: r.seen for name, r in recorded.items()}


def test_a_seed_gives_the_same_streams_and_the_streams_differ() -> None:
    a, b = RandomStreams.from_seed(3), RandomStreams.from_seed(3)
    for name in STREAMS:
        assert np.array_equal(getattr(a, name).random(5), getattr(b, name).random(5))
    fresh = RandomStreams.from_seed(3)
    assert len({getattr(fresh, name).random() for name in STREAMS}) == 3
    other, again = RandomStreams.from_seed(4), RandomStreams.from_seed(3)
    assert other.distance.random() != again.distance.random()


def test_the_modes_share_their_distance_draws_and_resampling_offsets() -> None:
    """The semantic run draws semantic candidates that the labels-only run never draws, and
    its map gains semantic edges; both still read the same distance uniforms and resampling
    offsets, node for node."""
    semantic, drawn = _draws("semantic")
    labels, labels_drawn = _draws("labels")
    assert drawn["semantic"] and not labels_drawn["semantic"]
    kinds = {e.kind for p in semantic.particles for e in p.edges}
    assert "semantic" in kinds  # the maps differ, the draws do not
    for name in ("distance", "resampling"):
        assert len(drawn[name]) == len(labels_drawn[name]) > 0
        assert all(np.array_equal(x, y) for x, y in zip(drawn[name], labels_drawn[name]))
    assert len(drawn["resampling"]) == len(semantic.nodes) - 1  # one offset a node after the first

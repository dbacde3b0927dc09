"""The filter's random numbers: one stream per use, read alike in every mode.

The engine draws for three things: the distance proposals (eq. 6: a uniform for each older
node, for each particle, at every node), the semantic proposals (eq. 9: for the nodes whose
labels changed) and resampling (one uniform offset). Drawn from one generator, every
semantic draw shifts the numbers that all later draws see, so the semantic run and the
labels-only run of one seed, which the benchmark's Table 3 sets side by side, differ by the
luck of their distance draws as much as by the edges that language proposed. On the
held-out tour at seed 2 the semantic run's top particle holds no semantic edge at all, yet
its closures of the hallway revisit went to other nodes than the labels-only run's, and
its hallway scored lower for it.

So each use has its own stream, spawned from the seed (numpy's ``SeedSequence``), and the
distance and resampling streams are read the same amount at every node whatever the mode
and the map: the distance stream one uniform per older node per particle (as it always
was), the resampling stream one offset per node, used or not. Runs of one seed in different
modes then share their distance draws and resampling offsets (common random numbers) and
differ by what their modes do. A seed's run stays deterministic, and every draw is still an
independent uniform, so the filter's distribution is the same.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RandomStreams:
    """The engine's three generators (module text)."""

    distance: np.random.Generator
    semantic: np.random.Generator
    resampling: np.random.Generator

    @classmethod
    def from_seed(cls, seed: int) -> RandomStreams:
        distance, semantic, resampling = (
            np.random.default_rng(child) for child in np.random.SeedSequence(seed).spawn(3)
        )
        return cls(distance, semantic, resampling)

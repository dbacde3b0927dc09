"""Library threads: BLAS on one thread once an engine exists (a product that two threads
round otherwise, on the 2-core machine here), OpenCV on one only while a replay's processes
share the cores (``tests/evaluation/test_node_stream.py``)."""

from __future__ import annotations

import json
import subprocess
import sys

SCRIPT = """
import json
import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits
from core.config import EngineConfig
from core.mapping.engine import Engine
from core.tours.io import TourReader
from core.tours.samples import resolve_tour
rng = np.random.default_rng(0)
x, u = rng.normal(size=(1313, 20)), rng.normal(size=(20, 20))
with threadpool_limits(limits=1, user_api="blas"):
    one = (x @ u).tobytes()
with TourReader(resolve_tour("stata_floor1")) as reader:
    Engine(reader.header, EngineConfig(particles=2))
threads = sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"})
print(json.dumps({"threads": threads, "same": (x @ u).tobytes() == one}))
"""


def test_an_engine_runs_blas_on_one_thread() -> None:
    """In a fresh interpreter: other tests' engines have pinned this one already."""
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True, timeout=300
    )
    run = json.loads(out.stdout.strip().splitlines()[-1])
    assert run["threads"] == [1]
    assert run["same"]  # the product as one thread rounds it, whatever the core count

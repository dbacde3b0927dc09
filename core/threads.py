"""The thread pools of the libraries the engine computes with: BLAS and OpenCV.

The engine runs BLAS on one thread. Its products are small, but some, such as the grounder's
1,313 x 20 by 20 x 20, round differently when OpenBLAS splits them over two threads than on
one. A map would then depend on the machine's core count, and a replay whose node builder
runs in a second process would differ from a replay without one. One thread also stops
OpenBLAS's idle threads from spinning on a core that the other process needs. OpenCV's
pool stays as it is, because its results do not depend on it, except while a replay's two
processes share the cores (``one_thread_each``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import cv2
from threadpoolctl import threadpool_limits


def single_threaded_blas() -> None:
    """BLAS on one thread from now on, in this process (idempotent, and cheap after
    the first call)."""
    global _pinned
    if not _pinned:
        threadpool_limits(limits=1, user_api="blas")
        _pinned = True


_pinned = False


@contextmanager
def one_thread_each() -> Iterator[None]:
    """BLAS and OpenCV on one thread while it lasts: for a process that shares the cores
    with another busy one (a replay's node worker), where a second thread only contends.
    Enter it before forking that process, which inherits it: a forked child must not resize
    OpenCV's pool, whose threads stayed in the parent (cv2.setNumThreads waits for them for
    ever)."""
    single_threaded_blas()
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(threads)

"""One thread for the numerical libraries, so that results do not depend on the machine.

OpenBLAS splits a matrix product or factorization over its threads and adds the partial results
in an order that depends on their number: ``scipy.linalg.expm`` of the same matrix differs in the
last bits with one and two threads. The thread count itself depends on the environment
(``OPENBLAS_NUM_THREADS``, which a Dask worker launcher sets to 1, the number of cores). A study's
units and their assembly run inside :func:`single_threaded`, so every executor, every machine
load and every thread setting give the same bits; the parallelism of a study is its processes.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from functools import cache

from threadpoolctl import ThreadpoolController, threadpool_info

__all__ = ["numerical_threads", "single_threaded"]


@cache
def _controller() -> ThreadpoolController:
    """The process's thread pools, found once (a search of the loaded libraries costs ~10 ms)
    after loading every library that brings one (numpy's and scipy's BLAS)."""
    import scipy.linalg  # noqa: F401  (its BLAS, loaded on first use otherwise)

    return ThreadpoolController()


@contextlib.contextmanager
def single_threaded() -> Iterator[None]:
    """Limit every BLAS and OpenMP thread pool of the process to one thread inside the block
    (restored on exit)."""
    with _controller().limit(limits=1):
        yield


def numerical_threads() -> dict[str, int]:
    """Threads of each loaded BLAS/OpenMP library now, by its file name (for checks)."""
    return {info["filepath"]: int(info["num_threads"]) for info in threadpool_info()}

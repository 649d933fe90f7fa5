"""A local process pool that is safe after compiled parallel kernels have run.

numba's threaded kernels (the FE element loop, ``Material.update(threads=True)``) run on GNU
OpenMP; a process that has used it must not ``fork()``: the child aborts ("fork() called from a
process already using GNU OpenMP, this is unsafe").  The pools of ``fits`` and ``impact`` are
therefore started with the ``spawn`` method: each worker is a fresh interpreter that imports the
task's module (the numba cache makes that quick).  Tasks must be module-level functions with
picklable arguments, as for any process pool.
"""
from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

__all__ = ["process_pool", "OwnedPool"]


def process_pool(max_workers: int) -> ProcessPoolExecutor:
    """A ``ProcessPoolExecutor`` of ``max_workers`` spawned (not forked) workers."""
    return ProcessPoolExecutor(max_workers=int(max_workers), mp_context=multiprocessing.get_context("spawn"))


class OwnedPool:
    """The executor of an object that may start its own pool: ``executor`` when one is given, else a
    :func:`process_pool` of ``workers`` when ``workers`` > 1 (owned: :meth:`release` shuts it down),
    else None (serial)."""

    def __init__(self, executor=None, workers: int = 1):
        self.owned = process_pool(workers) if executor is None and int(workers) > 1 else None
        self.executor = executor if executor is not None else self.owned

    def release(self):
        """Shut the owned pool down (a given executor is the caller's and stays up); returns the
        executor left: the given one, or None (serial)."""
        if self.owned is not None:
            self.owned.shutdown()
            self.owned = None
            self.executor = None
        return self.executor

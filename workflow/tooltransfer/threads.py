"""The thread limiters: torch's intra-op threads with the BLAS/OpenMP pools, or the BLAS pools alone."""

from __future__ import annotations

import contextlib
import functools


@contextlib.contextmanager
def limited_threads(threads: int | None, torch: bool = True):
    """Limit torch and BLAS/OpenMP threads of this process to ``threads`` (``None``: leave them);
    with ``torch`` false the BLAS/OpenMP pools alone, and torch is not imported.

    Under arithmetic ``reproducible`` every pool gets one thread
    (:func:`tooltransfer.arithmetic.job_threads`).
    """
    from threadpoolctl import threadpool_limits

    from .arithmetic import job_threads

    if threads is None:
        yield
        return
    threads = job_threads(threads)
    if not torch:
        with threadpool_limits(limits=threads):
            yield
        return
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        with threadpool_limits(limits=threads):
            yield
    finally:
        torch.set_num_threads(before)


@functools.cache
def _blas_controller():
    """One threadpoolctl controller for the process (creating one scans the loaded libraries)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def limited_blas_threads(threads: int):
    """Limit only the BLAS pools to ``threads`` (torch untouched; one under arithmetic
    ``reproducible``); cheap enough to enter per call."""
    from .arithmetic import job_threads

    return _blas_controller().limit(limits=job_threads(threads), user_api="blas")

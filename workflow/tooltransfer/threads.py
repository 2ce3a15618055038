"""The thread limiters: torch's intra-op threads with the BLAS/OpenMP pools, or the BLAS pools alone."""

from __future__ import annotations

import contextlib
import functools


@contextlib.contextmanager
def limited_threads(threads: int | None):
    """Limit torch and BLAS/OpenMP threads of this process to ``threads`` (``None``: leave them)."""
    import torch
    from threadpoolctl import threadpool_limits

    if threads is None:
        yield
        return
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
    """Limit only the BLAS pools to ``threads`` (torch untouched); cheap enough to enter per call."""
    return _blas_controller().limit(limits=int(threads), user_api="blas")

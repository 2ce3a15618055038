"""The one thread limiter: torch's intra-op threads and the BLAS/OpenMP pools of this process."""

from __future__ import annotations

import contextlib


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

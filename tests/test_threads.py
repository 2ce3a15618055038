"""The thread limiters: set for the block, restored after it."""

import torch
from threadpoolctl import threadpool_info

from tooltransfer.threads import limited_blas_threads, limited_threads


def blas_threads():
    return {p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"}


def test_limited_threads_sets_torch_and_blas_and_restores_torch():
    before = torch.get_num_threads()
    with limited_threads(1):
        assert torch.get_num_threads() == 1
        assert blas_threads() == {1}
    assert torch.get_num_threads() == before
    with limited_threads(None):
        assert torch.get_num_threads() == before


def test_limited_blas_threads_leaves_torch_alone():
    before = torch.get_num_threads()
    with limited_blas_threads(1):
        assert blas_threads() == {1}
        assert torch.get_num_threads() == before

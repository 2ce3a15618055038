"""The thread limiters: set for the block, restored after it."""

import json
import os
import sys

import torch
import yaml
from conftest import SHARED_RUN_CONFIGS, load_config, run_process
from threadpoolctl import threadpool_info

from tooltransfer import arithmetic
from tooltransfer.plan import align_config, resolve_config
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


def test_an_alignment_of_methods_without_torch_does_not_import_it(shared_run, tmp_path):
    """KEMA's alignment step, run as its job runs it, limits the BLAS pools and leaves torch
    unimported (a job start saved per projection); TL's imports it."""
    overlays = [yaml.safe_load(path.read_text()) for path in SHARED_RUN_CONFIGS]
    config = resolve_config(load_config(*overlays))
    features = sorted((shared_run / "results" / "features").glob("*/*.npz"))[:2]
    source, target = (f"{p.parent.name}_{p.stem}" for p in features)
    for method, imported in (("kema", False), ("tl", True)):
        args = {
            "source_features": str(features[0]),
            "target_features": str(features[1]),
            "latent": [str(tmp_path / f"{method}.npz")],
            "source": source,
            "target": target,
            "config": align_config(config, [method]),
            "modalities": ["audio"],
            "threads": 1,
            "settings": ["aug"],
            "method": method,
        }
        code = (
            "import json, logging, sys\n"
            "from tooltransfer.steps import transfer\n"
            f"transfer.align(**json.loads({json.dumps(json.dumps(args))}), log=logging.getLogger('t'))\n"
            "print('torch' in sys.modules)\n"
        )
        env = {**os.environ, **arithmetic.environment(config["arithmetic"])}  # as the job's
        res = run_process([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env)
        assert res.returncode == 0, res.stderr[-3000:]
        assert res.stdout.split()[-1] == str(imported), (method, res.stdout[-500:])
        assert (tmp_path / f"{method}.npz").is_file()

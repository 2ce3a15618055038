"""End-to-end runs of the real workflow (Snakemake) on a tiny simulated grid."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import ROOT, snakemake_command

# The tiny smoke-test config shipped with the workflow (also used by the scripts).
TINY = yaml.safe_load((ROOT / "config" / "tiny.yaml").read_text())


def snakemake(workdir, *args, configfile="tiny.yaml", check=True):
    cmd = [*snakemake_command(workdir, Path(workdir) / configfile), *args]
    env = dict(os.environ, PYTHONHASHSEED="0")
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if check and res.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{res.stdout[-3000:]}\n{res.stderr[-6000:]}")
    return res


def write_config(workdir, config, name="tiny.yaml"):
    Path(workdir, name).write_text(yaml.safe_dump(config))


def planned_jobs(res):
    """Job counts per rule from a dry run's summary table."""
    counts, on = {}, False
    for line in res.stdout.splitlines():
        parts = line.split()
        if parts[:2] == ["job", "count"]:
            on = True
            continue
        if on and len(parts) == 2 and parts[1].isdigit():
            if parts[0] != "total":
                counts[parts[0]] = int(parts[1])
        elif on and parts and not set(parts[0]) <= {"-"}:
            on = False
    return counts


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("tiny")
    write_config(workdir, TINY)
    snakemake(workdir, "--cores", "2")
    return workdir


@pytest.mark.slow
def test_tiny_run_produces_every_output(tiny_run):
    feats = sorted(tiny_run.glob("results/features/*/*.npz"))
    assert len(feats) == 4
    res = sorted(tiny_run.glob("results/transfer/*/*__*.json"))
    # all pairs of 4 contexts (12) in two settings
    assert len(res) == 24
    data = json.loads(res[0].read_text())
    assert data["dataset_source"] == "simulated"
    conds = {(r["classifier"], r["condition"]) for r in data["records"]}
    assert conds == {(c, k) for c in ("mlp", "svm") for k in ("baseline1", "baseline2", "tl", "kema")}
    assert {r["modality"] for r in data["records"]} == {"audio", "effort", "force", "fused"}
    assert len(data["splits"]) == 2 and all(len(s["novel"]) == 2 for s in data["splits"])
    rec = json.loads((tiny_run / "results/recognition/metal-scissor/2-stirring-slow.json").read_text())
    assert 0.0 <= rec["accuracy"] <= 1.0
    assert (tiny_run / "results/recognition/all_behaviors/plastic-spoon.json").exists()
    # every job wrote its log
    assert any(tiny_run.glob("logs/transfer_projection/aug/*.log"))
    assert "TL epoch" in next(tiny_run.glob("logs/transfer_projection/aug/*.log")).read_text()


@pytest.mark.slow
def test_nothing_to_do_after_a_complete_run(tiny_run):
    res = snakemake(tiny_run, "-n", "--cores", "2")
    assert planned_jobs(res) == {}, res.stdout[-2000:]


@pytest.fixture(scope="module")
def raw_run(tiny_run, tmp_path_factory):
    """The tiny grid again, read as a user's raw dataset (the simulated folder) and featurized."""
    workdir = tmp_path_factory.mktemp("raw")
    # the simulated recordings last 4 % of real ones: accepted as raw data (no minimum length)
    raw = dict(TINY, dataset={"source": "raw", "path": str(tiny_run / "resources/raw/simulated"),
                              "min_length_fraction": 0})
    write_config(workdir, raw)
    snakemake(workdir, "--cores", "2", "features")
    return workdir


@pytest.mark.slow
def test_raw_source_gives_the_simulated_runs_features(tiny_run, raw_run):
    for a in sorted(tiny_run.glob("results/features/*/*.npz")):
        b = raw_run / a.relative_to(tiny_run)
        with np.load(a) as x, np.load(b) as y:
            assert x.files == y.files
            for k in x.files:
                np.testing.assert_array_equal(x[k], y[k])


@pytest.mark.slow
def test_changing_one_contexts_raw_file_reruns_only_that_context(tiny_run, raw_run):
    from tooltransfer.io.raw import read_wav, write_wav

    wav = next(Path(tiny_run, "resources/raw/simulated/ur5_plastic-spoon/salt").glob(
        "trial-1_*/3-stirring-fast/audio/audio.wav"))
    samples, sr = read_wav(wav)
    write_wav(wav, 0.5 * samples, sr)  # new content (Snakemake ignores a bare touch: same checksum)
    assert planned_jobs(snakemake(raw_run, "-n", "features")) == {"featurize": 1, "features": 1}
    jobs = planned_jobs(snakemake(raw_run, "-n", "transfer"))
    # the projections involving plastic-spoon_3-stirring-fast: 3 as source + 3 as target, two settings
    assert jobs == {"featurize": 1, "transfer_projection": 24, "transfer": 1}, jobs


@pytest.mark.slow
def test_a_feature_override_reruns_only_that_context(tiny_run):
    # (an override that kept D the same: one that changes it is refused for a context in a projection)
    over = dict(TINY, features={"overrides": {"plastic-spoon_3-stirring-fast": {"hop_length": 256}}})
    write_config(tiny_run, over, "override.yaml")
    jobs = planned_jobs(snakemake(tiny_run, "-n", "features", configfile="override.yaml"))
    assert jobs == {"featurize": 1, "features": 1}, jobs


@pytest.mark.slow
def test_one_projection_can_be_rebuilt_alone(tiny_run):
    out = tiny_run / "results/transfer/aug/metal-scissor_2-stirring-slow__plastic-spoon_2-stirring-slow.json"
    before = out.read_bytes()
    out.unlink()
    snakemake(tiny_run, "--cores", "1", str(out.relative_to(tiny_run)), "--allowed-rules", "transfer_projection")
    assert out.read_bytes() == before  # deterministic: same config and seed, same bytes


def test_lint_is_clean_and_rules_are_snakefmt_formatted():
    lint = subprocess.run([sys.executable, "-m", "snakemake", "--lint"], cwd=ROOT, capture_output=True, text=True)
    assert lint.returncode == 0 and "Lints for" not in lint.stdout + lint.stderr, lint.stdout[-3000:]
    files = [str(ROOT / "Snakefile"), *map(str, sorted((ROOT / "workflow" / "rules").glob("*.smk")))]
    fmt = subprocess.run(["snakefmt", "--check", *files], capture_output=True, text=True)
    assert fmt.returncode == 0, fmt.stderr[-2000:]


def test_paper_config_plans_the_full_protocol_quickly(tmp_path):
    import time

    t0 = time.perf_counter()
    res = snakemake(tmp_path, "-n", configfile=str(ROOT / "config" / "paper.yaml"))
    elapsed = time.perf_counter() - t0
    jobs = planned_jobs(res)
    assert jobs["transfer_projection"] == 1740 and jobs["featurize"] == 30, jobs
    print(f"paper dry run: {elapsed:.1f} s")  # recorded, not asserted (timings are noisy here)


@pytest.mark.slow
def test_features_source_runs_exactly_what_the_file_holds(tmp_path):
    """A pickle with one behavior and only audio at D = 744: cross-tool transfer on that alone."""
    from tooltransfer.io.store import ContextData, write_discretized

    rng = np.random.default_rng(0)
    objects = ["chickpea", "empty", "metal-nut-bolt", "salt", "water"]
    rows = [(o, t) for o in objects for t in range(4)]
    centres = rng.normal(0, 1, (len(objects), 744))
    contexts = {
        (tool, "3-stirring-fast"): ContextData(
            {"audio": scale * centres[[objects.index(o) for o, _ in rows]] + rng.normal(0, 0.3, (len(rows), 744))},
            [o for o, _ in rows], [t for _, t in rows])
        for tool, scale in (("metal-scissor", 1.0), ("plastic-spoon", -2.0))
    }
    write_discretized(tmp_path / "dataset_discretized.bin", contexts)
    cfg = dict(TINY, dataset={"source": "features", "path": str(tmp_path / "dataset_discretized.bin")},
               contexts=dict(TINY["contexts"], behaviors=["2-stirring-slow", "3-stirring-fast"]))
    write_config(tmp_path, cfg)
    jobs = planned_jobs(snakemake(tmp_path, "-n", "transfer"))
    assert jobs == {"import_features": 1, "transfer_projection": 4, "transfer": 1}, jobs
    snakemake(tmp_path, "--cores", "2", "transfer")
    out = sorted(p.name for p in tmp_path.glob("results/transfer/aug/*.json"))
    assert out == ["metal-scissor_3-stirring-fast__plastic-spoon_3-stirring-fast.json",
                   "plastic-spoon_3-stirring-fast__metal-scissor_3-stirring-fast.json"]
    data = json.loads((tmp_path / "results/transfer/aug" / out[0]).read_text())
    assert data["modalities"] == ["audio"] and data["dataset_source"] == "features"
    assert {r["modality"] for r in data["records"]} == {"audio", "fused"}

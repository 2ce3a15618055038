"""The real workflow (Snakemake) on a tiny simulated grid: the fast tests read the session's
shared run (tests/conftest.py), the slow ones make runs of their own."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, SHARED_RUN_CONFIGS, planned_jobs, run_snakemake

# The tiny smoke-test config shipped with the workflow (also used by the scripts).
TINY = yaml.safe_load((ROOT / "config" / "tiny.yaml").read_text())


def write_config(workdir, config, name):
    path = Path(workdir, name)
    path.write_text(yaml.safe_dump(config))
    return path


def test_shared_run_produces_every_output(shared_run):
    feats = sorted(shared_run.glob("results/features/*/*.npz"))
    assert len(feats) == 4
    res = sorted(shared_run.glob("results/transfer/*/*__*.json"))
    # all pairs of 4 contexts (12), setting aug only
    assert len(res) == 12 and {p.parent.name for p in res} == {"aug"}
    data = json.loads(res[0].read_text())
    assert data["dataset_source"] == "simulated"
    conds = {(r["classifier"], r["condition"]) for r in data["records"]}
    assert conds == {(c, k) for c in ("mlp", "svm") for k in ("baseline1", "baseline2", "tl", "kema", "kema_aligned")}
    # the tiny grid's 5 objects are not the released folds' 15: seeded splits, said in the log
    assert data["protocol"]["object_splits_used"] == "seeded"
    log = (shared_run / "logs/transfer_projection/aug" / f"{res[0].stem}.log").read_text()
    assert "the released splits cannot apply" in log
    assert {r["modality"] for r in data["records"]} == {"audio", "effort", "force", "fused"}
    assert len(data["splits"]) == 1 and all(len(s["novel"]) == 2 for s in data["splits"])
    rec = json.loads((shared_run / "results/recognition/metal-scissor/2-stirring-slow.json").read_text())
    assert 0.0 <= rec["accuracy"] <= 1.0
    assert (shared_run / "results/recognition/all_behaviors/plastic-spoon.json").exists()
    tables = {p.name for p in shared_run.glob("results/tables/*")}
    assert {
        f"{t}.{ext}"
        for t in ("table1_recognition", "table2_transfer", "table3_delta", "ablations")
        for ext in ("csv", "md", "tex")
    } | {"delta_matrix.csv"} == tables
    assert {p.name for p in shared_run.glob("results/figures/*.png")} == {
        "fig2_illustrative.png",
        "fig3_context_map.png",
        "features.png",
    }
    # every job wrote its log
    assert any(shared_run.glob("logs/transfer_projection/aug/*.log"))
    assert "TL epoch" in next(shared_run.glob("logs/transfer_projection/aug/*.log")).read_text()


def test_nothing_to_do_after_a_complete_run(shared_run):
    res = run_snakemake(shared_run, "-n", "--cores", "2")
    assert planned_jobs(res) == {}, res.stdout[-2000:]


def test_command_line_overrides_equal_to_the_config_change_nothing(shared_run):
    """Typed as the config file's values: a job's params compare equal, so nothing reruns."""
    res = run_snakemake(shared_run, "-n", "--config", "protocol={repeats: 1}", "tl={epochs: 3, lr: 1.0e-4}")
    assert planned_jobs(res) == {}, res.stdout[-2000:]
    res = run_snakemake(shared_run, "-n", "--config", "tl={epochs: 4}")
    assert planned_jobs(res)["transfer_projection"] == 12, res.stdout[-2000:]


@pytest.fixture(scope="module")
def raw_run(shared_run, tmp_path_factory):
    """The shared run's simulated recordings read as a user's raw dataset, and featurized."""
    workdir = tmp_path_factory.mktemp("raw")
    # the simulated recordings are far shorter than real ones: accepted as raw data (no minimum length)
    raw = write_config(
        workdir,
        {"dataset": {"source": "raw", "path": str(shared_run / "resources/raw/simulated"), "min_length_fraction": 0}},
        "raw.yaml",
    )
    run_snakemake(workdir, "--cores", "2", "features", configfiles=(*SHARED_RUN_CONFIGS, raw))
    return workdir, raw


@pytest.mark.slow
def test_raw_source_gives_the_simulated_runs_features(shared_run, raw_run):
    for a in sorted(shared_run.glob("results/features/*/*.npz")):
        b = raw_run[0] / a.relative_to(shared_run)
        with np.load(a) as x, np.load(b) as y:
            assert x.files == y.files
            for k in x.files:
                np.testing.assert_array_equal(x[k], y[k])


@pytest.mark.slow
def test_changing_one_contexts_raw_file_reruns_only_that_context(shared_run, raw_run):
    from tooltransfer.io.raw import read_wav, write_wav

    workdir, raw = raw_run
    configs = (*SHARED_RUN_CONFIGS, raw)
    wav = next(
        Path(shared_run, "resources/raw/simulated/ur5_plastic-spoon/salt").glob(
            "trial-1_*/3-stirring-fast/audio/audio.wav"
        )
    )
    original = wav.read_bytes()
    samples, sr = read_wav(wav)
    try:
        write_wav(wav, 0.5 * samples, sr)  # new content (Snakemake ignores a bare touch: same checksum)
        assert planned_jobs(run_snakemake(workdir, "-n", "features", configfiles=configs)) == {
            "featurize": 1,
            "features": 1,
        }
        jobs = planned_jobs(run_snakemake(workdir, "-n", "transfer", configfiles=configs))
        # one featurization; the raw run made no projection yet, so all 12 are planned
        assert jobs == {"featurize": 1, "transfer_projection": 12, "transfer": 1}, jobs
    finally:
        wav.write_bytes(original)  # the shared run's recordings as they were


# (an override that keeps D: one that changes it is refused for a context in a projection)
def test_a_feature_override_reruns_only_that_context(shared_run, tmp_path):
    over = write_config(
        tmp_path, {"features": {"overrides": {"plastic-spoon_3-stirring-fast": {"hop_length": 256}}}}, "override.yaml"
    )
    jobs = planned_jobs(run_snakemake(shared_run, "-n", "features", configfiles=(*SHARED_RUN_CONFIGS, over)))
    assert jobs == {"featurize": 1, "features": 1}, jobs


def test_one_projection_can_be_rebuilt_alone(shared_run):
    out = shared_run / "results/transfer/aug/metal-scissor_2-stirring-slow__plastic-spoon_2-stirring-slow.json"
    before = out.read_bytes()
    out.unlink()
    try:
        run_snakemake(
            shared_run, "--cores", "1", str(out.relative_to(shared_run)), "--allowed-rules", "transfer_projection"
        )
        assert out.read_bytes() == before  # deterministic: same config and seed, same bytes
    finally:
        if not out.exists():
            out.write_bytes(before)


def test_lint_is_clean_and_rules_are_snakefmt_formatted():
    lint = subprocess.run([sys.executable, "-m", "snakemake", "--lint"], cwd=ROOT, capture_output=True, text=True)
    assert lint.returncode == 0 and "Lints for" not in lint.stdout + lint.stderr, lint.stdout[-3000:]
    files = [str(ROOT / "Snakefile"), *map(str, sorted((ROOT / "workflow" / "rules").glob("*.smk")))]
    fmt = subprocess.run(["snakefmt", "--check", *files], capture_output=True, text=True)
    assert fmt.returncode == 0, fmt.stderr[-2000:]


def test_paper_config_plans_the_full_protocol_quickly(tmp_path):
    import time

    t0 = time.perf_counter()
    res = run_snakemake(tmp_path, "-n", configfiles=(ROOT / "config" / "paper.yaml",))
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
            [o for o, _ in rows],
            [t for _, t in rows],
        )
        for tool, scale in (("metal-scissor", 1.0), ("plastic-spoon", -2.0))
    }
    write_discretized(tmp_path / "dataset_discretized.bin", contexts)
    cfg = dict(
        TINY,
        dataset={"source": "features", "path": str(tmp_path / "dataset_discretized.bin")},
        contexts=dict(TINY["contexts"], behaviors=["2-stirring-slow", "3-stirring-fast"]),
    )
    configs = (write_config(tmp_path, cfg, "features.yaml"),)
    jobs = planned_jobs(run_snakemake(tmp_path, "-n", "transfer", configfiles=configs))
    assert jobs == {"import_features": 1, "transfer_projection": 4, "transfer": 1}, jobs
    run_snakemake(tmp_path, "--cores", "2", "transfer", configfiles=configs)
    out = sorted(p.name for p in tmp_path.glob("results/transfer/aug/*.json"))
    assert out == [
        "metal-scissor_3-stirring-fast__plastic-spoon_3-stirring-fast.json",
        "plastic-spoon_3-stirring-fast__metal-scissor_3-stirring-fast.json",
    ]
    data = json.loads((tmp_path / "results/transfer/aug" / out[0]).read_text())
    assert data["modalities"] == ["audio"] and data["dataset_source"] == "features"
    assert {r["modality"] for r in data["records"]} == {"audio", "fused"}

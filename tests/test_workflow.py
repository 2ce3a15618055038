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
    assert conds == {(c, k) for c in ("mlp", "svm") for k in ("baseline1", "baseline2", "tl", "kema", "kema_aligned")}
    # the tiny grid's 5 objects are not the released folds' 15: seeded splits, said in the log
    assert data["protocol"]["object_splits_used"] == "seeded"
    log = (tiny_run / "logs/align_projection/aug" / f"{res[0].stem}.log").read_text()
    assert "the released splits cannot apply" in log
    assert {r["modality"] for r in data["records"]} == {
        "audio",
        "effort",
        "force",
        "fused",
        "fused:uniform",
        "fused:test_accuracy",
    }
    assert len(data["splits"]) == 2 and all(len(s["novel"]) == 2 for s in data["splits"])
    rec = json.loads((tiny_run / "results/recognition/metal-scissor/2-stirring-slow.json").read_text())
    assert 0.0 <= rec["accuracy"] <= 1.0
    assert (tiny_run / "results/recognition/all_behaviors/plastic-spoon.json").exists()
    # every fusion rule's fused records; the latent rows each alignment job cached
    assert {r["modality"] for r in data["records"] if "fusion" in r} == {
        "fused",
        "fused:uniform",
        "fused:test_accuracy",
    }
    assert len(sorted(tiny_run.glob("results/latent/*/*__*.npz"))) == 24
    assert (tiny_run / "results/tables/fusion.md").exists()
    # every job wrote its log
    assert "TL epoch" in next(tiny_run.glob("logs/align_projection/aug/*.log")).read_text()
    assert "classified in" in next(tiny_run.glob("logs/classify_projection/*.log")).read_text()


@pytest.mark.slow
def test_nothing_to_do_after_a_complete_run(tiny_run):
    res = snakemake(tiny_run, "-n", "--cores", "2")
    assert planned_jobs(res) == {}, res.stdout[-2000:]


@pytest.fixture(scope="module")
def raw_run(tiny_run, tmp_path_factory):
    """The tiny grid again, read as a user's raw dataset (the simulated folder) and featurized."""
    workdir = tmp_path_factory.mktemp("raw")
    raw = dict(TINY, dataset={"source": "raw", "path": str(tiny_run / "resources/raw/simulated")})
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

    wav = next(
        Path(tiny_run, "resources/raw/simulated/ur5_plastic-spoon/salt").glob(
            "trial-1_*/3-stirring-fast/audio/audio.wav"
        )
    )
    samples, sr = read_wav(wav)
    write_wav(wav, 0.5 * samples, sr)  # new content (Snakemake ignores a bare touch: same checksum)
    assert planned_jobs(snakemake(raw_run, "-n", "features")) == {"featurize": 1, "features": 1}
    jobs = planned_jobs(snakemake(raw_run, "-n", "transfer"))
    # the projections involving plastic-spoon_3-stirring-fast: 3 as source + 3 as target, two settings
    assert jobs == {"featurize": 1, "align_projection": 24, "classify_projection": 12, "transfer": 1}, jobs


@pytest.mark.slow
def test_a_feature_override_reruns_only_that_context(tiny_run):
    over = dict(TINY, features={"overrides": {"plastic-spoon_3-stirring-fast": {"time_bins": 5}}})
    write_config(tiny_run, over, "override.yaml")
    jobs = planned_jobs(snakemake(tiny_run, "-n", "features", configfile="override.yaml"))
    assert jobs == {"featurize": 1, "features": 1}, jobs


@pytest.mark.slow
def test_one_projection_can_be_rebuilt_alone(tiny_run):
    name = "metal-scissor_2-stirring-slow__plastic-spoon_2-stirring-slow"
    out, latent = tiny_run / f"results/transfer/aug/{name}.json", tiny_run / f"results/latent/aug/{name}.npz"
    before, latent_before = out.read_bytes(), latent.read_bytes()
    out.unlink()
    latent.unlink()
    snakemake(
        tiny_run,
        "--cores",
        "1",
        str(out.relative_to(tiny_run)),
        "--allowed-rules",
        "align_projection",
        "classify_projection",
    )
    # deterministic: same config and seed, same bytes
    assert out.read_bytes() == before and latent.read_bytes() == latent_before


@pytest.mark.slow
@pytest.mark.parametrize(
    "change",
    [
        {"mlp": {"epochs": 7}},
        {"classifiers": ["mlp", "svm", "knn"]},
        {"fusion": ["train_accuracy"]},
        {"svm": {"C": 2.0}},
    ],
)
def test_classifier_changes_rerun_classification_and_no_alignment(tiny_run, change):
    write_config(tiny_run, {**TINY, **change}, "changed.yaml")  # layered over config.yaml
    jobs = planned_jobs(snakemake(tiny_run, "-n", configfile="changed.yaml"))
    assert jobs.get("classify_projection") == 12, jobs
    assert not {"align_projection", "illustrative_latents", "featurize"} & set(jobs), jobs


@pytest.mark.slow
def test_an_encoder_change_realigns_every_projection(tiny_run):
    write_config(tiny_run, {**TINY, "tl": dict(TINY["tl"], epochs=4)}, "changed.yaml")
    jobs = planned_jobs(snakemake(tiny_run, "-n", configfile="changed.yaml"))
    assert jobs["align_projection"] == 24 and jobs["classify_projection"] == 12, jobs


@pytest.mark.slow
def test_the_shared_object_curve_is_its_own_target(tiny_run):
    # not part of `all`: the complete run planned none of it
    assert not (tiny_run / "results/curve").exists()
    jobs = planned_jobs(snakemake(tiny_run, "-n", "curve"))
    # the default: Fig. 2's projection and one cross-tool projection, 1..3 shared objects (tiny)
    assert jobs == {"align_curve": 6, "classify_curve": 6, "make_curve": 1, "curve": 1}, jobs
    snakemake(tiny_run, "--cores", "2", "curve")
    from tooltransfer.tables import read_csv

    curve = read_csv(tiny_run / "results/tables/curve.csv")
    assert sorted(set(curve.n_shared)) == [1, 2, 3]
    assert set(curve.task) == {"cross_tool", "cross_behavior"} and (curve.n_projections == 1).all()
    assert {"baseline1", "baseline2", "tl", "kema"} <= set(curve.condition)
    # the baselines do not depend on the alignment: one value for every count
    b1 = curve[curve.condition == "baseline1"].groupby("task").mean_percent.nunique()
    assert (b1 == 1).all()
    one = json.loads(next(tiny_run.glob("results/curve/transfer/aug/1/*.json")).read_text())
    assert one["n_shared"] == 1 and all(len(s["shared"]) == 1 for s in one["splits"])
    assert (tiny_run / "results/figures/curve.png").stat().st_size > 0


MS_GROUP = {
    "target": "plastic-spoon_2-stirring-slow",
    "sources": ["metal-scissor_2-stirring-slow", "plastic-spoon_3-stirring-fast"],
}
MS_JOBS = {"align_multi_source", "classify_multi_source", "make_multi_source_table"}


def test_multi_source_jobs_are_planned_only_with_the_task(tmp_path):
    # the tiny 2 x 2 grid: a same_tool group would have one source, so the default plans none
    write_config(tmp_path, TINY)
    res = snakemake(tmp_path, "-n")
    assert not MS_JOBS & set(planned_jobs(res)) and "no target of this run has two or more sources" in res.stderr
    write_config(tmp_path, dict(TINY, multi_source={"groups": [MS_GROUP]}))
    jobs = planned_jobs(snakemake(tmp_path, "-n"))
    assert {k: jobs.get(k) for k in MS_JOBS} == dict.fromkeys(MS_JOBS, 1), jobs
    # task off: nothing planned, and a group the run could not use is not checked
    off = {"groups": [{"target": "wooden-fork_6-poke", "sources": ["metal-scissor_6-poke", "plastic-spoon_6-poke"]}]}
    write_config(tmp_path, dict(TINY, multi_source=off, tasks=["cross_tool", "all_pairs"]))
    jobs = planned_jobs(snakemake(tmp_path, "-n"))
    assert not MS_JOBS & set(jobs) and jobs["align_projection"] == 24, jobs
    assert planned_jobs(snakemake(tmp_path, "-n", "multi_source")) == {"multi_source": 1}
    # task on: that group is refused with one line naming the key
    write_config(tmp_path, dict(TINY, multi_source=off))
    res = snakemake(tmp_path, "-n", check=False)
    assert res.returncode != 0
    assert "multi_source.groups[0]: wooden-fork_6-poke is not one of the run's contexts" in res.stdout + res.stderr


@pytest.mark.slow
def test_multi_source_group_runs_and_is_compared_with_its_sources(tiny_run):
    write_config(tiny_run, dict(TINY, multi_source={"groups": [MS_GROUP]}), "multi.yaml")
    # the single-source projections of the complete run are reused: no other job
    jobs = planned_jobs(snakemake(tiny_run, "-n", "multi_source", configfile="multi.yaml"))
    assert jobs == {**dict.fromkeys(MS_JOBS, 1), "multi_source": 1}, jobs
    snakemake(tiny_run, "--cores", "2", "multi_source", configfile="multi.yaml")
    res = json.loads((tiny_run / "results/multi_source/aug/explicit/plastic-spoon_2-stirring-slow.json").read_text())
    assert res["group"] == "explicit" and res["sources"] == MS_GROUP["sources"]
    assert res["source"] == "+".join(MS_GROUP["sources"]) and res["task"] == "other"
    assert {r["condition"] for r in res["records"]} == {"baseline1", "baseline2", "tl"}
    from tooltransfer.tables import read_csv

    table = read_csv(tiny_run / "results/tables/multi_source.csv")
    assert len(table) == 1 and table.loc[0, "n_sources"] == 2
    assert table.loc[0, "best_source"] in MS_GROUP["sources"]
    assert (tiny_run / "results/tables/multi_source.md").read_text().count("SIMULATED") == 1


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
    assert jobs["align_projection"] == 1740 and jobs["classify_projection"] == 870, jobs
    assert jobs["featurize"] == 30, jobs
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
    write_config(tmp_path, cfg)
    jobs = planned_jobs(snakemake(tmp_path, "-n", "transfer"))
    assert jobs == {"import_features": 1, "align_projection": 4, "classify_projection": 2, "transfer": 1}, jobs
    snakemake(tmp_path, "--cores", "2", "transfer")
    out = sorted(p.name for p in tmp_path.glob("results/transfer/aug/*.json"))
    assert out == [
        "metal-scissor_3-stirring-fast__plastic-spoon_3-stirring-fast.json",
        "plastic-spoon_3-stirring-fast__metal-scissor_3-stirring-fast.json",
    ]
    data = json.loads((tmp_path / "results/transfer/aug" / out[0]).read_text())
    assert data["modalities"] == ["audio"] and data["dataset_source"] == "features"
    assert {r["modality"] for r in data["records"]} == {"audio", "fused", "fused:uniform", "fused:test_accuracy"}

"""The real workflow (Snakemake) on a tiny simulated grid: the fast tests read the session's
shared run (tests/conftest.py), the slow ones make runs of their own."""

import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, SHARED_RUN_CONFIGS, load_config, planned_jobs, run_process, run_snakemake, snakemake_command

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
    log = (shared_run / "logs/align_projection/tl" / f"{res[0].stem}.log").read_text()
    assert "the released splits cannot apply" in log
    modalities = {"audio", "effort", "force", "fused", "fused:uniform", "fused:test_accuracy"}
    assert {r["modality"] for r in data["records"]} == modalities
    # every fusion rule's fused records
    assert {r["modality"] for r in data["records"] if "fusion" in r} == {
        "fused",
        "fused:uniform",
        "fused:test_accuracy",
    }
    assert len(data["splits"]) == 1 and all(len(s["novel"]) == 2 for s in data["splits"])
    rec = json.loads((shared_run / "results/recognition/metal-scissor/2-stirring-slow.json").read_text())
    assert 0.0 <= rec["accuracy"] <= 1.0
    fused = json.loads((shared_run / "results/recognition/all_behaviors/plastic-spoon.json").read_text())
    assert fused["arithmetic"] == rec["arithmetic"] and fused["arithmetic"]["mode"] == "reproducible"
    assert set(fused["machine"]) == {"cpu", "isa", "threads"} and fused["code"] == rec["code"]
    tables = {p.name for p in shared_run.glob("results/tables/*")}
    assert {
        f"{t}.{ext}"
        for t in ("table1_recognition", "table2_transfer", "table3_delta", "ablations", "fusion")
        for ext in ("csv", "md", "tex")
    } | {"delta_matrix.csv", "transfer_summary.csv"} == tables
    assert {p.name for p in shared_run.glob("results/figures/*.png")} == {
        "fig2_illustrative.png",
        "fig3_context_map.png",
        "features.png",
    }
    # the latent rows each alignment job cached; every job wrote its log
    # (one file per projection and method)
    assert len(sorted(shared_run.glob("results/latent/aug/tl/*__*.npz"))) == 12
    assert len(sorted(shared_run.glob("results/latent/aug/kema/*__*.npz"))) == 12
    assert "TL epoch" in next(shared_run.glob("logs/align_projection/tl/*.log")).read_text()
    assert "KEMA alignments" in next(shared_run.glob("logs/align_projection/kema/*.log")).read_text()
    assert "classified in" in next(shared_run.glob("logs/classify_projection/*.log")).read_text()


def test_the_transfer_tables_and_fig3_come_from_the_transfer_summary(shared_run):
    from tooltransfer.evaluation.variants import resolve
    from tooltransfer.reporting import tables

    path = shared_run / "results/tables/transfer_summary.csv"
    assert path.read_text().startswith("# provenance: SIMULATED data")
    summary = tables.read_summary(path)
    # 12 projections × 2 classifiers × 5 conditions × 1 repeat × 6 modalities (3 fused, one per rule)
    assert len(summary) == 12 * 2 * 5 * 6
    assert summary.accuracy.between(0.0, 1.0).all()  # fractions, not percent
    assert dict(zip(summary.modality, summary.fusion)) == {
        "audio": "", "effort": "", "force": "",
        "fused": "train_accuracy", "fused:uniform": "uniform", "fused:test_accuracy": "test_accuracy",
    }  # fmt: skip
    data = json.loads(next(shared_run.glob("results/transfer/aug/*__*.json")).read_text())
    mine = summary[(summary.source == data["source"]) & (summary.target == data["target"])]
    key = ["classifier", "condition", "modality", "repeat"]
    got = {tuple(r[k] for k in key): r["accuracy"] for r in mine.to_dict("records")}
    assert got == {tuple(r[k] for k in key): r["accuracy"] for r in data["records"]}
    # the rendered tables are the summary's, as the step renders them
    cfg = resolve(load_config(*(yaml.safe_load(p.read_text()) for p in SHARED_RUN_CONFIGS)))
    n_novel = len(cfg["contexts"]["objects"]) - cfg["protocol"]["shared_objects"]
    built = tables.transfer_tables(
        summary, ddof=cfg["tables"]["std_ddof"], chance=1 / n_novel, alpha=cfg["tables"]["chance_alpha"]
    )
    for name, table in built.items():
        md = (shared_run / f"results/tables/{name}.md").read_text()
        provenance = md.rstrip("\n").splitlines()[-1].strip("*")
        assert md == tables.to_markdown(table, tables.default_caption(table), provenance), name
    # in the DAG: a new summary remakes the transfer tables and Fig. 3, and nothing else
    jobs = planned_jobs(run_snakemake(shared_run, "-n", "--forcerun", "summarize_transfer"))
    assert jobs == {"summarize_transfer": 1, "make_transfer_tables": 1, "fig3_context_map": 1, "all": 1}, jobs


def test_nothing_to_do_after_a_complete_run(shared_run):
    res = run_snakemake(shared_run, "-n", "--cores", "2")
    assert planned_jobs(res) == {}, res.stdout[-2000:]


def test_the_same_values_in_another_layering_change_nothing(shared_run, tmp_path):
    """The Snakefile's own config left implicit (found in the working directory, as in a
    checkout), or the values given in another key order: the same config, nothing reruns."""
    tiny, small = SHARED_RUN_CONFIGS
    shuffled = tmp_path / small.name  # the same name: a config is named after its last file
    values = yaml.safe_load(small.read_text())
    shuffled.write_text(yaml.safe_dump(dict(reversed(list(values.items()))), sort_keys=False))
    own = shared_run / "config" / "config.yaml"
    own.parent.mkdir()
    shutil.copy(ROOT / "config" / "config.yaml", own)
    try:
        for files in ((tiny, small), (tiny, shuffled)):
            cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]
            cmd += ["--directory", str(shared_run), "--configfile", *map(str, files), "-n"]
            res = run_process(cmd, capture_output=True, text=True, env=dict(os.environ, PYTHONHASHSEED="0"))
            assert res.returncode == 0 and planned_jobs(res) == {}, res.stdout[-2000:] + res.stderr[-2000:]
    finally:
        shutil.rmtree(own.parent)


def test_command_line_overrides_equal_to_the_config_change_nothing(shared_run):
    """Typed as the config file's values: a job's params compare equal, so nothing reruns."""
    res = run_snakemake(shared_run, "-n", "--config", "protocol={repeats: 1}", "tl={epochs: 3, lr: 1.0e-4}")
    assert planned_jobs(res) == {}, res.stdout[-2000:]
    res = run_snakemake(shared_run, "-n", "--config", "tl={epochs: 4}")
    jobs = planned_jobs(res)
    assert jobs["align_projection"] == 12 and jobs["classify_projection"] == 12, jobs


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
    original, st = wav.read_bytes(), wav.stat()
    samples, sr = read_wav(wav)
    try:
        write_wav(wav, 0.5 * samples, sr)  # new content (Snakemake ignores a bare touch: same checksum) ...
        os.utime(wav, ns=(st.st_atime_ns, st.st_mtime_ns))  # ... with its old mtime kept (cp -p, rsync -a)
        assert planned_jobs(run_snakemake(workdir, "-n", "features", configfiles=configs)) == {
            "featurize": 1,
            "features": 1,
        }
        jobs = planned_jobs(run_snakemake(workdir, "-n", "transfer", configfiles=configs))
        # one featurization; the raw run made no projection yet, so all 12 are planned
        # (one alignment per projection and method: TL, KEMA)
        assert jobs == {"featurize": 1, "align_projection": 24, "classify_projection": 12, "transfer": 1}, jobs
    finally:
        wav.write_bytes(original)  # the shared run's recordings as they were


# (an override that keeps D: one that changes it is refused for a context in a projection)
def test_a_feature_override_reruns_only_that_context(shared_run, tmp_path):
    over = write_config(
        tmp_path, {"features": {"overrides": {"plastic-spoon_3-stirring-fast": {"hop_length": 256}}}}, "override.yaml"
    )
    jobs = planned_jobs(run_snakemake(shared_run, "-n", "features", configfiles=(*SHARED_RUN_CONFIGS, over)))
    assert jobs == {"featurize": 1, "features": 1}, jobs


def test_adding_or_changing_one_method_plans_that_methods_alignments_only(shared_run):
    """Latents are cached per method: adding CORAL to the finished run, or changing one KEMA
    option, plans one alignment per projection (of that method) and the classifications; TL
    is not retrained."""
    n = len(list(shared_run.glob("results/transfer/aug/*__*.json")))
    added = run_snakemake(shared_run, "-n", "transfer", "--config", "methods=[tl,kema,coral]")
    assert planned_jobs(added) == {"align_projection": n, "classify_projection": n, "transfer": 1}
    assert "output: results/latent/aug/coral/" in added.stdout and "output: results/latent/aug/tl/" not in added.stdout
    changed = run_snakemake(shared_run, "-n", "transfer", "--config", "kema={'mu': 0.25}")
    assert planned_jobs(changed) == {"align_projection": n, "classify_projection": n, "transfer": 1}
    assert (
        "output: results/latent/aug/kema/" in changed.stdout and "output: results/latent/aug/tl/" not in changed.stdout
    )


def test_another_arithmetic_remakes_the_recordings_and_features(shared_run):
    """Features made in one arithmetic are not reused by a run in the other."""
    jobs = planned_jobs(run_snakemake(shared_run, "-n", "features", "--config", "arithmetic=fast"))
    n_tools = len({p.parent.name for p in (shared_run / "results" / "features").glob("*/*.npz")})
    n_contexts = len(list((shared_run / "results" / "features").glob("*/*.npz")))
    assert jobs == {"simulate_tool": n_tools, "featurize": n_contexts, "features": 1}, jobs


def test_one_projection_can_be_rebuilt_alone(shared_run):
    name = "metal-scissor_2-stirring-slow__plastic-spoon_2-stirring-slow"
    files = [shared_run / f"results/transfer/aug/{name}.json"]
    files += [shared_run / f"results/latent/aug/{method}/{name}.npz" for method in ("tl", "kema")]
    before = [p.read_bytes() for p in files]
    for p in files:
        p.unlink()
    try:
        run_snakemake(
            shared_run,
            "--cores",
            "1",
            str(files[0].relative_to(shared_run)),
            "--allowed-rules",
            "align_projection",
            "classify_projection",
        )
        # deterministic: same config and seed, same bytes
        assert [p.read_bytes() for p in files] == before
    finally:
        for p, b in zip(files, before):
            if not p.exists():
                p.write_bytes(b)


@pytest.mark.parametrize(
    "change",
    [
        {"mlp": {"epochs": 7}},
        {"classifiers": ["mlp", "svm", "knn"]},
        {"fusion": ["train_accuracy"]},
        {"svm": {"C": 2.0}},
    ],
)
def test_classifier_changes_rerun_classification_and_no_alignment(shared_run, tmp_path, change):
    changed = write_config(tmp_path, change, "changed.yaml")
    jobs = planned_jobs(run_snakemake(shared_run, "-n", configfiles=(*SHARED_RUN_CONFIGS, changed)))
    assert jobs.get("classify_projection") == 12, jobs
    assert not {"align_projection", "illustrative_latents", "featurize"} & set(jobs), jobs


@pytest.mark.slow
def test_the_shared_object_curve_is_its_own_target(shared_run):
    from tooltransfer.reporting.tables import read_csv

    # not part of `all`: the complete run planned none of it
    assert not (shared_run / "results/curve").exists()
    jobs = planned_jobs(run_snakemake(shared_run, "-n", "curve"))
    # the default: Fig. 2's projection and one cross-tool projection, 1..3 shared objects (tiny)
    assert jobs == {"align_curve": 6, "classify_curve": 6, "make_curve": 1, "curve": 1}, jobs
    made = [shared_run / "results/curve", shared_run / "results/tables/curve.csv"]
    made += [shared_run / f"results/figures/curve.{ext}" for ext in ("png", "pdf")]
    try:
        run_snakemake(shared_run, "--cores", "2", "curve")
        curve = read_csv(shared_run / "results/tables/curve.csv")
        assert sorted(set(curve.n_shared)) == [1, 2, 3]
        assert set(curve.task) == {"cross_tool", "cross_behavior"} and (curve.n_projections == 1).all()
        assert {"baseline1", "baseline2", "tl", "kema"} <= set(curve.condition)
        # the baselines do not depend on the alignment: one value for every count
        b1 = curve[curve.condition == "baseline1"].groupby("task").mean_percent.nunique()
        assert (b1 == 1).all()
        one = json.loads(next(shared_run.glob("results/curve/transfer/aug/1/*.json")).read_text())
        assert one["n_shared"] == 1 and all(len(s["shared"]) == 1 for s in one["splits"])
        assert (shared_run / "results/figures/curve.png").stat().st_size > 0
    finally:  # the shared run as it was
        shutil.rmtree(made[0], ignore_errors=True)
        for p in made[1:]:
            p.unlink(missing_ok=True)


MS_GROUP = {
    "target": "plastic-spoon_2-stirring-slow",
    "sources": ["metal-scissor_2-stirring-slow", "plastic-spoon_3-stirring-fast"],
}
MS_JOBS = {"align_multi_source", "classify_multi_source", "make_multi_source_table"}


def test_planning_imports_neither_torch_nor_the_signal_model(tmp_path):
    """A dry run parses the workflow without torch or scipy (its signal processing or linear algebra)."""
    python, *rest = snakemake_command(tmp_path, ROOT / "config" / "tiny.yaml")
    res = run_process([python, "-X", "importtime", *rest, "-n", "-q"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-3000:]
    imported = {line.rsplit("|", 1)[1].strip() for line in res.stderr.splitlines() if line.startswith("import time:")}
    assert "tooltransfer.plan" in imported  # the workflow was parsed
    assert not imported & {"torch", "scipy.signal", "scipy.linalg"}


def test_multi_source_jobs_are_planned_only_with_the_task(tmp_path):
    def dry(config, *args, check=True):
        configs = (write_config(tmp_path, config, "multi.yaml"),)
        return run_snakemake(tmp_path, "-n", *args, configfiles=configs, check=check)

    # the tiny 2 x 2 grid: a same_tool group would have one source, so the default plans none
    res = dry(TINY)
    assert not MS_JOBS & set(planned_jobs(res)) and "no target of this run has two or more sources" in res.stderr
    jobs = planned_jobs(dry(dict(TINY, multi_source={"groups": [MS_GROUP]})))
    assert {k: jobs.get(k) for k in MS_JOBS} == dict.fromkeys(MS_JOBS, 1), jobs
    # task off: nothing planned, and a group the run could not use is not checked
    off = {"groups": [{"target": "wooden-fork_6-poke", "sources": ["metal-scissor_6-poke", "plastic-spoon_6-poke"]}]}
    jobs = planned_jobs(dry(dict(TINY, multi_source=off, tasks=["cross_tool", "all_pairs"])))
    assert not MS_JOBS & set(jobs) and jobs["align_projection"] == 24, jobs
    assert planned_jobs(dry(dict(TINY, multi_source=off, tasks=["cross_tool", "all_pairs"]), "multi_source")) == {
        "multi_source": 1
    }
    # task on: that group is refused with one line naming the key
    res = dry(dict(TINY, multi_source=off), check=False)
    assert res.returncode != 0
    assert "multi_source.groups[0]: wooden-fork_6-poke is not one of the run's contexts" in res.stdout + res.stderr


@pytest.mark.slow
def test_multi_source_group_runs_and_is_compared_with_its_sources(shared_run, tmp_path):
    from tooltransfer.reporting.tables import read_csv

    configs = (*SHARED_RUN_CONFIGS, write_config(tmp_path, {"multi_source": {"groups": [MS_GROUP]}}, "multi.yaml"))
    made = [shared_run / "results/multi_source"]
    made += [shared_run / f"results/tables/multi_source.{ext}" for ext in ("csv", "md", "tex")]
    try:
        # the single-source projections of the complete run are reused: no other job
        jobs = planned_jobs(run_snakemake(shared_run, "-n", "multi_source", configfiles=configs))
        assert jobs == {**dict.fromkeys(MS_JOBS, 1), "multi_source": 1}, jobs
        run_snakemake(shared_run, "--cores", "2", "multi_source", configfiles=configs)
        path = shared_run / "results/multi_source/aug/explicit/plastic-spoon_2-stirring-slow.json"
        res = json.loads(path.read_text())
        assert res["group"] == "explicit" and res["sources"] == MS_GROUP["sources"]
        assert res["source"] == "+".join(MS_GROUP["sources"]) and res["task"] == "other"
        assert {r["condition"] for r in res["records"]} == {"baseline1", "baseline2", "tl"}
        table = read_csv(shared_run / "results/tables/multi_source.csv")
        assert len(table) == 1 and table.loc[0, "n_sources"] == 2
        assert table.loc[0, "best_source"] in MS_GROUP["sources"]
        assert (shared_run / "results/tables/multi_source.md").read_text().count("SIMULATED") == 1
    finally:  # the shared run as it was
        shutil.rmtree(made[0], ignore_errors=True)
        for p in made[1:]:
            p.unlink(missing_ok=True)


def test_lint_is_clean_and_rules_are_snakefmt_formatted():
    lint = run_process([sys.executable, "-m", "snakemake", "--lint"], cwd=ROOT, capture_output=True, text=True)
    assert lint.returncode == 0 and "Lints for" not in lint.stdout + lint.stderr, lint.stdout[-3000:]
    files = [str(ROOT / "Snakefile"), *map(str, sorted((ROOT / "workflow" / "rules").glob("*.smk")))]
    fmt = run_process(["snakefmt", "--check", *files], capture_output=True, text=True)
    assert fmt.returncode == 0, fmt.stderr[-2000:]


def test_paper_config_plans_the_full_protocol_quickly(tmp_path):
    import time

    t0 = time.perf_counter()
    res = run_snakemake(tmp_path, "-n", configfiles=(ROOT / "config" / "paper.yaml",))
    elapsed = time.perf_counter() - t0
    jobs = planned_jobs(res)
    assert jobs["align_projection"] == 2 * 870 and jobs["classify_projection"] == 870, jobs  # TL, KEMA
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
    configs = (write_config(tmp_path, cfg, "features.yaml"),)
    jobs = planned_jobs(run_snakemake(tmp_path, "-n", "transfer", configfiles=configs))
    assert jobs == {"import_features": 1, "align_projection": 4, "classify_projection": 2, "transfer": 1}, jobs
    run_snakemake(tmp_path, "--cores", "2", "transfer", configfiles=configs)
    out = sorted(p.name for p in tmp_path.glob("results/transfer/aug/*.json"))
    assert out == [
        "metal-scissor_3-stirring-fast__plastic-spoon_3-stirring-fast.json",
        "plastic-spoon_3-stirring-fast__metal-scissor_3-stirring-fast.json",
    ]
    data = json.loads((tmp_path / "results/transfer/aug" / out[0]).read_text())
    assert data["modalities"] == ["audio"] and data["dataset_source"] == "features"
    assert {r["modality"] for r in data["records"]} == {"audio", "fused", "fused:uniform", "fused:test_accuracy"}


def test_logging_changes_rerun_no_computation(shared_run, tmp_path):
    """tl.log_every reaches the alignment jobs as a resource: changing it reruns no alignment,
    classification or recognition (only what carries the config hash in its provenance line)."""
    logs = sorted((shared_run / "logs" / "align_projection" / "tl").glob("*.log"))
    assert logs and " TL epoch 2/3: " in logs[0].read_text()  # the tiny config logs every epoch
    changed = write_config(tmp_path, {"tl": {"log_every": 2}}, "changed.yaml")
    jobs = planned_jobs(run_snakemake(shared_run, "-n", configfiles=(*SHARED_RUN_CONFIGS, changed)))
    computing = {"featurize", "recognize_context", "align_projection", "classify_projection", "illustrative_latents"}
    assert not computing & set(jobs), jobs

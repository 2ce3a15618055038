import json

import numpy as np
import pytest

from tooltransfer.device import cpu_has_bf16
from tooltransfer.lab.bench import ncm_transfer_accuracy, synthetic_projection, tl_throughput
from tooltransfer.methods.stacked import cpp_compiler_available


def test_ncm_transfer_accuracy_known_answer():
    Zs = np.array([[0.0, 0.0], [0.2, 0.0], [5.0, 5.0], [5.2, 5.0]])
    ys = np.array([0, 0, 1, 1])
    Zn = np.array([[0.1, 0.3], [4.0, 4.0], [1.0, 1.0]])
    assert ncm_transfer_accuracy(Zs, ys, Zn, np.array([0, 1, 1])) == 2 / 3


def test_synthetic_projection_shapes():
    Xs, ys, Xt, yt, Xn, yn = synthetic_projection(7, 30, 20, seed=1)
    assert Xs.shape == (30, 7) and Xt.shape == (20, 7) and Xn.shape == (40, 7)
    assert set(ys) == set(range(15)) and set(yn) == {1, 4, 7, 10, 13}
    assert set(yt) == set(range(15)) - set(yn)


@pytest.mark.parametrize(
    "update",
    [
        "eager",
        pytest.param(
            "compiled",
            marks=[
                pytest.mark.slow,
                pytest.mark.skipif(  # compiling takes ~20 s
                    not cpp_compiler_available(), reason="no C++ compiler for torch.compile's CPU kernels"
                ),
            ],
        ),
    ],
)
def test_benchmark_runs_and_reports_json(update):
    """A smoke run at paper size (no timing is asserted: this is a benchmark)."""
    r = tl_throughput(
        n_encoders=2,
        d=20,
        n_source=60,
        n_target=40,
        timed_epochs=1,
        naive_encoders=1,
        accuracy_epochs=1,
        accuracy_seeds=1,
        threads=1,
        stack_sizes=(1, 2),
        precision="bf16",
        update=update,
    )
    json.dumps(r)
    assert r["stacked"]["update"] == update and r["optimizer_floor"]["update"] == update
    assert r["naive"]["s_per_encoder"] > 0 and r["stacked"]["s_per_encoder"] > 0
    assert r["ratio"] > 0 and r["n_encoders"] == 2
    assert 0 <= r["accuracy"]["naive_mean"] <= 1 and 0 <= r["accuracy"]["stacked_mean"] <= 1
    assert set(r["profile_3_epochs"]["seconds"]) >= {"matmul", "optimizer", "casts_and_copies"}
    floor = r["optimizer_floor"]
    assert floor["n_params_per_encoder"] == 20 * 1000 + 1000 + 1000 * 500 + 500 + 500 * 250 + 250 + 250 * 125 + 125
    assert floor["adam_ms_per_encoder_step"] > 0 and floor["max_ratio_with_free_matmuls"] > 0
    roof = r["roofline"]
    assert roof["bandwidth_GBps"] > 0 and roof["matmul_TFLOPS"] > 0
    assert roof["max_ratio_perfect_overlap"] >= roof["max_ratio_no_overlap"] > 0
    assert [s["encoders"] for s in r["stack_scaling"]] == [1, 2]
    assert all(s["ms_per_encoder_step"] > 0 for s in r["stack_scaling"])


def test_step_flops_and_bytes_known_answer():
    from tooltransfer.lab.bench import step_bytes, step_flops

    # 2 layers 3 -> 4 -> 5 on 6 rows: forward 2*6*(12 + 20), weight gradients the same,
    # input gradient of the second layer only 2*6*20
    assert step_flops([3, 4, 5], 6) == 2 * 6 * (12 + 20) * 2 + 2 * 6 * 20
    assert step_bytes(10, 2) == 10 * (28 + 6)


def _result(source, accs, condition="tl"):
    return {
        "source": source,
        "target": "t",
        "setting": "aug",
        "records": [
            {"repeat": i, "classifier": "mlp", "condition": condition, "modality": "fused", "accuracy": a}
            for i, a in enumerate(accs)
        ]
        + [{"repeat": 0, "classifier": "svm", "condition": condition, "modality": "fused", "accuracy": 0.0}],
    }


def test_precision_agreement_known_answer():
    from tooltransfer.lab.bench import precision_agreement

    a = [_result("p", [0.5, 0.7]), _result("q", [0.4, 0.4]), _result("only_a", [1.0, 1.0])]
    b = [_result("p", [0.4, 0.6]), _result("q", [0.4, 0.4])]
    r = precision_agreement(a, b)
    assert r["projections"] == 2
    assert np.isclose(r["mean_a"], (0.6 + 0.4) / 2) and np.isclose(r["mean_b"], (0.5 + 0.4) / 2)
    assert np.isclose(r["difference_mean"], 0.05) and r["projections_identical"] == 1
    assert np.isclose(r["difference_std"], np.std([0.1, 0.0], ddof=1))
    # repeat noise: var 0.02 (p, both runs) and 0 (q), over 2 repeats each -> sqrt(mean([0.01, 0, 0.01, 0]))
    assert np.isclose(r["repeat_noise_se_per_projection"], np.sqrt(0.005))


def test_benchmark_summary_from_snakemake_files(tmp_path):
    from tooltransfer.lab.bench import read_benchmark_dir, summarize_benchmarks

    header = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    for rel, sec, rss in [
        ("featurize/a/x.tsv", 2.0, 100.0),
        ("featurize/a/y.tsv", 4.0, 300.0),
        ("align_projection/aug/p.tsv", 30.0, 900.0),
    ]:
        f = tmp_path / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(header + f"{sec}\t0:00:0{int(sec) % 10}\t{rss}\t1\t1\t1\t0\t0\t50\t1\n")
    s = summarize_benchmarks(read_benchmark_dir(tmp_path))
    assert [r["rule"] for r in s] == ["align_projection", "featurize"]
    feat = s[1]
    assert feat["jobs"] == 2 and feat["job_seconds"] == 6.0 and feat["mean_s"] == 3.0
    assert feat["max_s"] == 4.0 and feat["max_rss_mb"] == 300.0 and feat["cpu_seconds"] == 2.0


# ------------------------------------------------------------------ the exact early exit's measurement


def _contexts():
    from tooltransfer.io.store import ContextData
    from tooltransfer.vocabulary import OBJECTS

    rng = np.random.default_rng(0)
    rows = [(o, t) for o in OBJECTS for t in range(10)]
    base = rng.normal(size=(len(OBJECTS), 3))[[OBJECTS.index(o) for o, _ in rows]]

    def make(shift):
        return ContextData(
            {"audio": base + shift + rng.normal(0, 0.1, base.shape), "force": base[:, :2] * 2 - shift},
            [o for o, _ in rows],
            [t for _, t in rows],
        )

    return make(0.0), make(3.0)


def test_projection_tl_job_is_the_protocols_training():
    """Known answer: the job's repeat-0 encoder of a modality, trained alone, gives bitwise the
    latent features the protocol's own repeat-0 training gives (Fig. 2's illustrative_latents)."""
    from tooltransfer.evaluation.alignment import illustrative_latents
    from tooltransfer.evaluation.params import ProtocolParams
    from tooltransfer.lab.freeze import projection_tl_job
    from tooltransfer.methods.triplet import fit_triplet_encoders

    src, tgt = _contexts()
    tl = dict(hidden=(8,), latent_dim=3, epochs=2, device="cpu", precision="fp32")
    params = ProtocolParams(repeats=3, tl=tl)
    names = dict(source="metal-scissor_2-stirring-slow", target="plastic-spoon_2-stirring-slow")
    job = projection_tl_job(src, tgt, modalities=["audio", "force"], params=params, **names)
    assert len(job["seeds"]) == 6 and [x.shape for x in job["X_source"][:2]] == [
        (200, 3),
        (200, 2),
    ]  # 150 real + 10 drawn per novel object
    assert all(len(y) == 200 and len(set(y)) == 10 for y in job["y_target"])  # 10 shared objects
    ref = illustrative_latents(src, tgt, modality="force", params=params, **names)
    one = {k: v[1:2] for k, v in job.items()}  # entry 1: repeat 0, force
    enc = fit_triplet_encoders(**one, **tl)
    assert enc.transform(0, src.X["force"], "source").tobytes() == ref["latent_source"].tobytes()
    assert enc.transform(0, tgt.X["force"], "target").tobytes() == ref["latent_target"].tobytes()


def test_freeze_epochs_known_answer():
    from tooltransfer.lab.freeze import freeze_epochs

    # encoder 0: quiet from epoch 2, bound < 0.5 from epoch 3 -> frozen after epoch 4;
    # encoder 1: quiet and fixed at epoch 2, a hinge >= 0 at epoch 3, again quiet 4-5 -> after 5;
    # encoder 2: never quiet
    active = np.array([[0.5, 0.5, 0.1], [0.0, 0.0, 0.1], [0.0, 0.1, 0.1], [0.0, 0.0, 0.1], [0.0, 0.0, 0.1]])
    drift = np.array([[np.inf] * 3, [9.0, 0.1, np.inf], [0.4, np.inf, np.inf], [0.1, 0.2, np.inf], [0.0, 0.1, np.inf]])
    assert freeze_epochs(active, drift).tolist() == [4, 5, 0]


def test_freeze_profile_and_early_exit_benchmark_report_json():
    """Smoke run of both (no timing is asserted): a stack that freezes within 300 epochs."""
    from tooltransfer.lab.freeze import early_exit_benchmark, freeze_profile

    rng = np.random.default_rng(0)
    ys, yt = np.repeat(np.arange(5), 6), np.repeat(np.arange(3), 6)
    job = {
        "X_source": [rng.normal(size=(30, D)) for D in (9, 5)],
        "y_source": [ys, ys],
        "X_target": [rng.normal(size=(18, D)) + 1 for D in (9, 5)],
        "y_target": [yt, yt],
        "seeds": [1, 2],
    }
    tl = dict(hidden=(16,), latent_dim=4, epochs=300, batch_size=8, lr=1e-2, log_every=50)
    prof = freeze_profile(job, **tl, precision="bf16")
    json.dumps(prof)
    assert prof["epochs"] == 300 and np.array(prof["active_fraction"]).shape == (300, 2)
    assert all(0 < f < 300 for f in prof["frozen_after"])
    assert all(c <= f for c, f in zip(prof["last_epoch_with_a_change"], prof["frozen_after"]))
    r = early_exit_benchmark(job, threads=(1,), precisions=("fp32", "bf16"), **tl)
    json.dumps(r)
    bf16 = cpu_has_bf16()
    assert [run["precision"] for run in r["runs"]] == ["fp32", "bf16"][: 1 + bf16]
    assert ("bf16" in r["precisions_left_out"]) == (not bf16)
    for run in r["runs"]:
        assert run["bitwise_equal"] == {
            "weights": True,
            "latent_features": True,
            "final_loss": True,
            "logged_losses": True,
        }
        assert run["early_exit"] == "exact" and run["epochs_trained"] == max(run["frozen_after"]) < 300
        assert run["encoder_epochs_trained"] == sum(run["frozen_after"])  # frozen ones left the stack
        assert run["compaction"] == "frozen encoders leave the stack"
        assert run["full"]["logged_epochs_wall_cpu_s"][-1][0] == 300
        assert run["exact"]["logged_epochs_wall_cpu_s"][-1][0] == run["epochs_trained"]
        assert len(run["full"]["load_average_before_after"]) == 2 and run["full"]["wall_s"] > 0
        assert run["full"]["cpu_s"] > 0 and run["paper_cpu_hours_full"] > 0
        ratio = run["paper_cpu_hours_exact_if_every_job_stops_alike"] / run["paper_cpu_hours_full"]
        assert ratio == pytest.approx(run["exact_over_full_cpu"])
    run = r["runs"][-1]
    assert run["dtype"] == ("bfloat16" if bf16 else "float32")
    if bf16:
        assert run["frozen_after"] == prof["frozen_after"]  # the profile (bf16) predicts the exit


@pytest.mark.slow
def test_benchmark_early_exit_rule_at_reduced_size(tmp_path):
    """`snakemake bench`'s early-exit rule end to end on the tiny grid's features (one repeat,
    tiny encoders, 40 epochs): fp32 (the default arithmetic's) at 1 and 2 threads, never and exact, bitwise
    equal (that the exit skips epochs is tested in test_freeze_profile_and_early_exit_benchmark_report_json)."""
    from conftest import ROOT, run_snakemake

    overlay = tmp_path / "bench.yaml"
    overlay.write_text("bench: {early_exit: {repeats: 1, epochs: 40, threads: [1, 2], precisions: [fp32, bf16]}}\n")
    run_snakemake(
        tmp_path,
        "--cores",
        "2",
        "results/benchmarks/early_exit.json",
        configfiles=(ROOT / "config" / "tiny.yaml", overlay),
    )
    r = json.loads((tmp_path / "results/benchmarks/early_exit.json").read_text())
    # The default arithmetic (reproducible) computes in fp32: bf16 is left out with the reason
    # (the library-level benchmark of bf16 is test_freeze_profile_and_early_exit_benchmark_report_json).
    assert r["arithmetic"]["mode"] == "reproducible"
    assert [(x["precision"], x["threads"]) for x in r["runs"]] == [("fp32", 1), ("fp32", 2)]
    assert r["precisions_left_out"]["bf16"].startswith("arithmetic reproducible computes in fp32")
    for run in r["runs"]:
        assert all(run["bitwise_equal"].values()) and run["epochs"] == 40
        assert run["early_exit"] == "exact" and 0 < run["epochs_trained"] <= 40
    assert (tmp_path / "logs/benchmark/early_exit.log").read_text().count("bitwise equal") == len(r["runs"])

"""The measurements behind the protocol's decisions, on small known inputs."""

import numpy as np
import pytest
from scipy.stats import ortho_group
from test_protocol import FAST, context, turned

from tooltransfer.evaluation.params import ProtocolParams
from tooltransfer.lab import diagnose
from tooltransfer.methods import kema as km


def test_paired_summary_and_fused_means():
    rec = [
        {"repeat": r, "classifier": "mlp", "condition": c, "modality": m, "accuracy": a}
        for r, (c, m, a) in enumerate([("tl", "fused", 0.5), ("tl", "fused", 1.0), ("tl", "audio", 0.0)])
    ]
    assert diagnose.fused_means({"records": rec}) == {("mlp", "tl"): 0.75}
    base = [{("mlp", "tl"): 0.5}, {("mlp", "tl"): 0.25}, {("mlp", "tl"): 0.75}]
    other = [{("mlp", "tl"): 0.75}, {("mlp", "tl"): 0.25}, {("mlp", "tl"): 1.0}]
    (s,) = diagnose.paired_summary(base, other)
    assert (s["base"], s["other"], s["n_projections"]) == (0.5, pytest.approx(2 / 3), 3)
    assert s["difference"] == pytest.approx(1 / 6)
    assert s["difference_se"] == pytest.approx(np.std([0.25, 0, 0.25], ddof=1) / np.sqrt(3))


def test_band_summary():
    C = np.array([[1.0, -1.0, 0.5, np.nan], [0.0, -0.5, np.nan, np.nan]])
    out = diagnose.band_summary(C, bands=((1, 2), (3, 4), (5, 9)))
    assert out == [
        {"dimensions": "1-2", "n": 4, "mean": -0.125, "negative_share": 0.5},
        {"dimensions": "3-4", "n": 1, "mean": 0.5, "negative_share": 0.0},
    ]


def test_kema_correlations_of_a_rotated_target():
    params = ProtocolParams(repeats=2, **FAST)
    out = diagnose.kema_correlations(
        context(1),
        context(2, turned),
        source="metal-scissor_2-stirring-slow",
        target="plastic-spoon_2-stirring-slow",
        setting="aug",
        modalities=["audio", "force"],
        params=params,
    )
    assert set(out) == {"shared", "novel", "novel_aligned"}
    for C in out.values():
        assert C.shape == (2 * 2, 100)
        assert np.all(np.isfinite(C[:, 0])) and np.all(np.abs(C[np.isfinite(C)]) <= 1 + 1e-12)
    # the first latent dimension orders the shared objects alike in both contexts
    assert np.all(out["shared"][:, 0] > 0.9)


def test_rank_routes_count_by_matlabs_rule_and_measure_the_margin():
    # exact singular values 3, 1e-3 and 1e-13 (ten times the tolerance 20 * eps(3)), rotated symmetric
    Q = ortho_group.rvs(20, random_state=np.random.default_rng(3))
    tol = 20 * np.spacing(3.0)
    M = Q @ np.diag(np.r_[3.0, -1e-3, 10 * tol, np.zeros(17)]) @ Q.T
    M = (M + M.T) / 2
    out = diagnose.rank_routes(M)
    assert out["svd"] == out["eigh"] == 3 == km.matlab_rank(M)
    assert out["decades"] == pytest.approx(1.0, abs=0.05)  # the 10 x tol value; the zeros round to ~eps


def test_kema_ranks_of_every_call_of_a_projection():
    params = ProtocolParams(repeats=2, **FAST)
    problem = dict(
        source="metal-scissor_2-stirring-slow",
        target="plastic-spoon_2-stirring-slow",
        setting="aug",
        modalities=["audio", "force"],
        params=params,
    )
    records = diagnose.kema_ranks(context(1), context(2, turned), **problem)
    assert [r["modality"] for r in records] == ["audio", "force"] * 2
    summary = diagnose.rank_summary(records)
    assert summary["problems"] == 4
    # the ranks KEMA used are the SVD route's
    for (_, _, (*_, info), _), r in zip(diagnose.kema_problems(context(1), context(2, turned), **problem), records):
        assert info["ranks"]["KAK"] == r["KAK"]["svd"] and info["ranks"]["B"] == r["B"]["svd"]


def test_diagnose_config_resolves_tl_for_the_arithmetic(tmp_path):
    """The diagnostics train in the run's arithmetic: under the default (reproducible) TL is fp32
    on the CPU, as in the workflow's jobs; a fast config keeps ``auto`` for the machine."""
    assert {k: diagnose.load_config()["tl"][k] for k in ("device", "precision")} == {
        "device": "cpu",
        "precision": "fp32",
    }
    fast = tmp_path / "fast.yaml"
    fast.write_text("arithmetic: fast\n")
    assert diagnose.load_config([fast])["tl"]["precision"] == "auto"


def test_compare_arms_are_validated_before_anything_trains():
    config = diagnose.load_config()
    (arm,) = diagnose.arm_configs(config, ["tl.epochs=7,kema.mu=0.25"])
    assert arm["tl"]["epochs"] == 7 and arm["kema"]["mu"] == 0.25 and config["tl"]["epochs"] != 7
    with pytest.raises(SystemExit, match=r"^arm tl.epochs=0: config tl.epochs: 0 is less than the minimum of 1"):
        diagnose.arm_configs(config, ["tl.epochs=0"])
    with pytest.raises(SystemExit, match=r"^tl.nothing=1: expected SECTION.KEY=VALUE with a key of the config"):
        diagnose.arm_configs(config, ["tl.nothing=1"])


def test_method_differences_are_paired_per_projection():
    base = [
        {("mlp", "baseline1"): 0.9, ("mlp", "tl"): 0.5, ("mlp", "kema"): 0.25, ("mlp", "coral"): 0.75},
        {("mlp", "baseline1"): 0.9, ("mlp", "tl"): 0.75, ("mlp", "kema"): 0.25, ("mlp", "coral"): 0.5},
    ]
    out = {r["condition"]: r for r in diagnose.method_differences(base, ["tl"])}
    assert set(out) == {"kema - tl", "coral - tl"}
    assert out["coral - tl"]["difference"] == 0.0 and out["coral - tl"]["n_projections"] == 2
    assert out["kema - tl"]["difference"] == pytest.approx(-0.375)
    assert out["kema - tl"]["difference_se"] == pytest.approx(np.std([-0.25, -0.5], ddof=1) / np.sqrt(2))

"""Transfer methods behind one interface: known answers of the shipped baselines, the checks a
plug-in meets at planning, and a plug-in through the protocol."""

import re
from dataclasses import replace

import numpy as np
import pytest
import yaml
from conftest import ROOT, SHARED_RUN_CONFIGS, run_snakemake
from scipy.stats import ortho_group
from test_protocol import FAST, context, turned

from tooltransfer import methods
from tooltransfer.evaluation.classification import run_projection
from tooltransfer.evaluation.params import ProtocolParams
from tooltransfer.methods.coral import coral_map
from tooltransfer.methods.procrustes import class_means

PARAMS = ProtocolParams(repeats=1, **FAST)


def rotated_scaled(seed=0, n_classes=6, per=8, d=3, s=2.5):
    rng = np.random.default_rng(seed)
    R = ortho_group.rvs(d, random_state=rng)
    y = np.repeat(np.arange(n_classes), per)
    Xs = rng.normal(size=(len(y), d)) + 3 * rng.normal(size=(n_classes, d))[y]
    return Xs, y, s * Xs @ R + 1.5, R, s


def test_procrustes_recovers_a_rotation_and_scale_exactly():
    Xs, y, Xt, R, s = rotated_scaled()
    shared = y < 4  # fitted on the shared objects only (their 4 centred means span the 3 dimensions)
    fs, ft = methods.BUILTIN["procrustes"].fit(Xs[shared], y[shared], Xt[shared], y[shared], rng=None)
    novel = ~shared
    np.testing.assert_allclose(fs(Xs[novel]), Xt[novel], atol=1e-10)  # novel objects land on the target's rows
    np.testing.assert_array_equal(ft(Xt), Xt)


def test_coral_gives_the_source_the_targets_covariance():
    Xs, y, Xt, _, _ = rotated_scaled(1, per=40)
    A = coral_map(Xs, Xt, eps=1e-9)
    Z = (Xs - Xs.mean(0)) @ A
    np.testing.assert_allclose(np.cov(Z, rowvar=False), np.cov(Xt, rowvar=False), rtol=1e-6, atol=1e-8)
    fs, _ = methods.BUILTIN["coral"].fit(Xs, y, Xt, y, rng=None, eps=1.0)
    np.testing.assert_allclose(fs(Xs).mean(0), Xt.mean(0), atol=1e-12)
    with pytest.raises(ValueError, match="one width in both contexts"):
        coral_map(Xs, Xt[:, :2])


def test_class_means_in_order():
    X = np.array([[0.0], [2.0], [10.0], [20.0]])
    np.testing.assert_array_equal(class_means(X, [1, 1, 0, 0], [0, 1]), [[15.0], [1.0]])


def _projection(names, modalities, params=PARAMS):
    """One projection of the protocol's test contexts (a rotated target) with ``names`` only."""
    return run_projection(
        context(1),
        context(2, turned),
        source="metal-scissor_2-stirring-slow",
        target="plastic-spoon_2-stirring-slow",
        setting="aug",
        modalities=modalities,
        methods=names,
        classifiers=["mlp"],
        params=params,
    )


@pytest.mark.parametrize("method", ["coral", "procrustes"])
def test_a_shipped_baseline_runs_through_the_protocol(method):
    res = _projection([method], ["audio", "force"])
    assert res["conditions"] == ["baseline1", "baseline2", method]
    fused = [r["accuracy"] for r in res["records"] if r["condition"] == method and r["modality"] == "fused"]
    assert len(fused) == 1 and 0.0 <= fused[0] <= 1.0


PLUGIN = """
import numpy as np
from tooltransfer.methods import RowMethod


class Mean(RowMethod):
    name = "{name}"
    label = "Mean shift"

    def fit(self, Xs, ys, Xt, yt, *, rng, **options):
        shift = Xt.mean(axis=0) - Xs.mean(axis=0)
        return (lambda X: X + shift), (lambda X: {target})


example = Mean()
"""


def _plugin(tmp_path, name="mean", target="X"):
    path = tmp_path / "mine.py"
    path.write_text(PLUGIN.format(name=name, target=target))
    return f"{path}:example"


def test_a_plugin_from_a_file_is_loaded_checked_and_runs(tmp_path):
    plugins = {"mean": _plugin(tmp_path)}
    (m,) = methods.resolve(["mean"], plugins, PARAMS)
    assert m.name == "mean" and m.conditions(PARAMS) == ("mean",)
    assert len(methods.source_digest(_plugin(tmp_path))) == 64
    res = _projection(["tl", "mean"], ["audio"], replace(PARAMS, plugins=plugins))
    assert res["conditions"] == ["baseline1", "baseline2", "tl", "mean"]


@pytest.mark.parametrize(
    ("name", "target", "spec", "message"),
    [
        ("mean", "X", None, None),
        ("tl", "X", None, "the name 'tl' is taken"),
        ("other", "X", None, "the method is named 'other', not 'mean'"),
        ("mean", "X[:1]", None, "test rows of 'mean' of shape (1, 3), expected (4, 3)"),
        ("mean", "X", "nothing.py:example", "nothing.py: no such file"),
        ("mean", "X", "FILE:missing", "has no 'missing'"),
        ("mean", "X", "os:path", "not a transfer method (no name, label, conditions, align)"),
    ],
)
def test_a_plugin_that_does_not_meet_the_interface_is_refused_in_one_line(tmp_path, name, target, spec, message):
    good = _plugin(tmp_path, name=name, target=target)
    spec = good if spec is None else spec.replace("FILE", good.rpartition(":")[0])
    if message is None:
        methods.resolve(["mean"], {"mean": spec}, PARAMS)
        return
    with pytest.raises(ValueError) as err:
        methods.resolve([name if name == "tl" else "mean"], {name if name == "tl" else "mean": spec}, PARAMS)
    assert str(err.value).startswith(f"config plugins.{'tl' if name == 'tl' else 'mean'}")
    assert message in str(err.value) and "\n" not in str(err.value)


def _docs_blocks():
    text = (ROOT / "docs" / "methods.md").read_text()
    python = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    layer = next(b for b in re.findall(r"```yaml\n(.*?)```", text, re.S) if "methods:" in b)
    return python, layer


def test_the_docs_example_method_meets_the_interface(tmp_path, monkeypatch):
    python, layer = _docs_blocks()
    (tmp_path / "my_method.py").write_text(python)
    monkeypatch.chdir(tmp_path)
    config = yaml.safe_load(layer)
    (m,) = methods.resolve(["example"], config["plugins"], PARAMS)
    assert m.name == "example" and config["methods"][-1] == "example"
    assert len(python.strip().splitlines()) <= 35


@pytest.mark.slow
def test_the_docs_example_method_runs_through_the_workflow(tmp_path):
    """docs/methods.md's two blocks, as written, through snakemake on the tiny config."""
    python, layer = _docs_blocks()
    work = tmp_path / "work"
    work.mkdir()
    (work / "my_method.py").write_text(python)
    (work / "mine.yaml").write_text(layer)
    figure = "results/figures/fig3_context_map_example.png"
    run_snakemake(work, "--cores", "2", "tables", figure, configfiles=(*SHARED_RUN_CONFIGS, work / "mine.yaml"))
    out = work / "results"
    table = (out / "tables" / "table2_transfer.csv").read_text()
    assert "example" in table
    summary = (out / "tables" / "transfer_summary.csv").read_text()
    assert ",example," in summary
    # a block of its own in every table, printed by its label, and its AΔ matrix and Fig. 3
    for name in ("table2_transfer", "table3_delta", "fusion"):
        assert "Mean shift" in (out / "tables" / f"{name}.md").read_text(), name
    assert (out / "tables" / "delta_matrix_example.csv").is_file()
    assert (out / "figures" / "fig3_context_map_example.png").stat().st_size > 0


@pytest.mark.slow
def test_adding_a_method_to_a_finished_run_leaves_the_other_methods_as_they_were(shared_run, tmp_path):
    """CORAL added to a copy of the finished shared run: TL's and KEMA's latent files are not
    rewritten and every baseline, TL and KEMA cell of the summary stays bitwise; CORAL's rows
    join; removing it again drops its block from the tables."""
    import shutil

    work = tmp_path / "work"
    shutil.copytree(shared_run, work, symlinks=True)
    latents = sorted(work.glob("results/latent/aug/*/*.npz"))
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in latents}
    summary = work / "results" / "tables" / "transfer_summary.csv"
    old_rows = set(summary.read_text().splitlines()[1:])  # under the provenance line

    (work / "coral.yaml").write_text("methods: [tl, kema, coral]\n")
    run_snakemake(work, "--cores", "2", "tables", configfiles=(*SHARED_RUN_CONFIGS, work / "coral.yaml"))
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in latents} == before
    assert len(list(work.glob("results/latent/aug/coral/*.npz"))) == len(latents) // 2
    new_rows = summary.read_text().splitlines()[1:]
    header, *rows = new_rows
    kept = [r for r in rows if ",coral," not in r]
    assert {header, *kept} <= old_rows | {header} and len(kept) == len(old_rows) - 1
    assert any(",coral," in r for r in rows)
    assert "CORAL" in (work / "results" / "tables" / "table2_transfer.md").read_text()

    run_snakemake(work, "--cores", "2", "tables")
    assert "CORAL" not in (work / "results" / "tables" / "table2_transfer.md").read_text()
    assert set(summary.read_text().splitlines()[1:]) == old_rows

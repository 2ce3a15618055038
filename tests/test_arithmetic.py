"""The arithmetic of a run: its pins, its record in the result files, its name in the provenance
line, and the same results on other CPU kinds (the reproducible digests of the shared run)."""

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, SHARED_RUN_CONFIGS, run_process, snakemake_command

from tooltransfer import arithmetic, digests
from tooltransfer.provenance import describe

#: digests of the shared run's results under arithmetic reproducible (tests/conftest.py: the
#: tiny config with tests/small_run.yaml). The tests run on different CPU kinds over time: this
#: file is the cross-machine check. Change it only with a commit that says why the bits changed:
#:   python tests/test_arithmetic.py <shared run folder>   (writes it anew)
DIGESTS = ROOT / "tests" / "data" / "reproducible_digests.json"
#: a machine of another kind, as far as the libraries can tell: no AVX-512 for torch, MKL and
#: oneDNN, another OpenBLAS kernel family (Zen's)
OTHER_CPU_KIND = {
    "ATEN_CPU_CAPABILITY": "default",
    "MKL_ENABLE_INSTRUCTIONS": "AVX2",
    "MKL_CBWR": "AUTO",
    "ONEDNN_MAX_CPU_ISA": "AVX2",
    "OPENBLAS_CORETYPE": "Zen",
}
#: the rules whose jobs take config resources.threads threads
TRAINING_RULES = ("recognize_context", "align_projection", "classify_projection", "illustrative_latents")


def test_environment_pins_every_library_under_reproducible_only():
    env = arithmetic.environment("reproducible")
    assert env[arithmetic.MODE_VARIABLE] == "reproducible"
    assert {k: env[k] for k in arithmetic.PINS} == arithmetic.PINS
    assert set(arithmetic.PINS) == {
        "MKL_CBWR",
        "ATEN_CPU_CAPABILITY",
        "ONEDNN_MAX_CPU_ISA",
        "OPENBLAS_CORETYPE",
        "NPY_DISABLE_CPU_FEATURES",
        "NUMBA_CPU_NAME",
    }
    assert {k: env[k] for k in arithmetic.ONE_THREAD} == {k: "1" for k in arithmetic.ONE_THREAD}
    assert arithmetic.environment("fast") == {arithmetic.MODE_VARIABLE: "fast"}
    with pytest.raises(ValueError, match="config arithmetic: 'exact' is not one of reproducible, fast"):
        arithmetic.environment("exact")


def test_reproducible_resolves_auto_to_fp32_on_the_cpu_and_refuses_the_rest():
    tl = {"device": "auto", "precision": "auto", "epochs": 3}
    assert arithmetic.resolve_tl("reproducible", tl) == {"device": "cpu", "precision": "fp32", "epochs": 3}
    assert arithmetic.resolve_tl("fast", tl) == tl
    with pytest.raises(ValueError, match=r"^config tl.precision: 'bf16' is not reproducible .* arithmetic: fast"):
        arithmetic.resolve_tl("reproducible", {**tl, "precision": "bf16"})
    with pytest.raises(ValueError, match=r"^config tl.device: 'cuda' is not reproducible"):
        arithmetic.resolve_tl("reproducible", {**tl, "device": "cuda"})


def test_a_job_without_its_pins_or_without_avx2_is_refused():
    env = arithmetic.environment("reproducible")
    arithmetic.check_job(env, flags={"avx2", "fma", "sse2"}, dispatch=())
    arithmetic.check_job({arithmetic.MODE_VARIABLE: "fast"}, flags=set())  # fast: nothing to check
    with pytest.raises(RuntimeError, match=r"OPENBLAS_CORETYPE='Zen' instead of the pins"):
        arithmetic.check_job({**env, "OPENBLAS_CORETYPE": "Zen"}, flags={"avx2", "fma"}, dispatch=())
    with pytest.raises(RuntimeError, match=r"NPY_DISABLE_CPU_FEATURES=None instead of the pins"):
        arithmetic.check_job({k: v for k, v in env.items() if k != "NPY_DISABLE_CPU_FEATURES"}, dispatch=())
    with pytest.raises(RuntimeError, match=r"numpy dispatches to AVX512_SKX in this job although"):
        arithmetic.check_job(env, flags={"avx2", "fma"}, dispatch=["AVX512_SKX"])
    with pytest.raises(RuntimeError, match=r"needs a CPU with avx2/fma; .* lacks avx2: set arithmetic: fast"):
        arithmetic.check_job(env, flags={"sse2", "fma"}, dispatch=())


def test_the_pins_switch_numpys_dispatch_beyond_avx2_off():
    """A process started under the pins dispatches numpy's loops to nothing beyond AVX2
    (X86_V3), whatever the CPU offers; numpy names every pinned-off target it knows."""
    code = (
        "import json, numpy\nfrom tooltransfer import arithmetic\n"
        "print(json.dumps([arithmetic.numpy_dispatch(), numpy._core._multiarray_umath.__cpu_dispatch__]))"
    )
    env = {**os.environ, **arithmetic.environment("reproducible")}
    out = run_process([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    beyond, targets = json.loads(out.stdout)
    assert beyond == []
    assert set(arithmetic.PINS["NPY_DISABLE_CPU_FEATURES"].split()) <= set(targets)


def test_features_made_in_another_arithmetic_are_refused(tmp_path, monkeypatch):
    from tooltransfer.io.store import save_context
    from tooltransfer.steps.common import load_features

    path = tmp_path / "f.npz"
    X = {"audio": np.arange(12.0).reshape(4, 3)}
    monkeypatch.setenv(arithmetic.MODE_VARIABLE, "fast")
    save_context(path, X, ["chickpea", "chickpea", "chia-seed", "chia-seed"], [0, 1, 0, 1], meta=arithmetic.record())
    assert load_features(path).meta["arithmetic"]["mode"] == "fast"
    monkeypatch.setenv(arithmetic.MODE_VARIABLE, "reproducible")
    with pytest.raises(
        ValueError, match=rf"^{path}: made in arithmetic fast \(fp32, .*this job computes in reproducible"
    ):
        load_features(path)
    save_context(path, X, ["chickpea", "chickpea", "chia-seed", "chia-seed"], [0, 1, 0, 1])  # no record: passes
    assert load_features(path).meta == {}


def test_isa_levels_known_answers(tmp_path):
    assert arithmetic.isa_level({"avx2", "fma"}) == "AVX2"
    assert arithmetic.isa_level({"avx2", "fma", "avx512f", "avx512bw", "avx512vl"}) == "AVX512"
    assert arithmetic.isa_level({"avx2", "fma", "avx512f", "avx512bw", "avx512vl", "avx512_bf16"}) == "AVX512-BF16"
    assert arithmetic.isa_level({"avx2", "fma", "amx_bf16", "avx512_bf16"}) == "AMX"
    assert arithmetic.isa_level({"sse2"}) == "below AVX2"
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: Test CPU 9000\nflags\t\t: fpu sse2 avx2 fma\n")
    assert arithmetic.cpu_model(info) == "Test CPU 9000"
    assert arithmetic.cpu_flags(info) == {"fpu", "sse2", "avx2", "fma"}


def test_tables_refuse_result_files_of_two_arithmetics():
    a = {"mode": "reproducible", "precision": "fp32", "code_path": "AVX2"}
    b = {"mode": "fast", "precision": "bf16", "code_path": "AMX"}
    assert arithmetic.label(a) == "reproducible (fp32, AVX2)"
    assert arithmetic.common([("x.json", a), ("y.json", dict(a))]) == a
    with pytest.raises(
        ValueError, match=r"^z.json was computed in arithmetic fast \(bf16, AMX\) .*, x.json in reproducible"
    ):
        arithmetic.common([("x.json", a), ("y.json", a), ("z.json", b)])
    with pytest.raises(ValueError, match=r"^old.json: no 'arithmetic' entry"):
        arithmetic.common([("x.json", a), ("old.json", None)])


def test_reproducible_jobs_compute_on_one_thread():
    """A two-thread job computes on one under reproducible (torch's and OpenBLAS's pools), on two under fast."""
    code = (
        "import numpy, torch\nfrom threadpoolctl import threadpool_info\nfrom tooltransfer.threads import limited_threads\n"
        "with limited_threads(2):\n"
        "    print(torch.get_num_threads(), sorted({(i['user_api'], i['num_threads']) for i in threadpool_info()}))\n"
    )
    for mode, n in (("reproducible", 1), ("fast", 2)):
        env = {k: v for k, v in os.environ.items() if k not in arithmetic.ONE_THREAD}
        env.update(arithmetic.environment(mode))
        out = run_process([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        assert out.stdout.startswith(f"{n} ") and f"('blas', {n})" in out.stdout, (mode, out.stdout)


def test_digests_leave_out_the_machine_only(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps({"records": [1, 2], "machine": {"cpu": "A"}}))
    b.write_text(json.dumps({"machine": {"cpu": "B", "threads": 2}, "records": [1, 2]}))
    assert digests.digest(a) == digests.digest(b)
    b.write_text(json.dumps({"machine": {"cpu": "B"}, "records": [1, 3]}))
    assert digests.digest(a) != digests.digest(b)
    assert "line 1" in digests.first_difference(a, b)
    x, y = tmp_path / "x.npz", tmp_path / "y.npz"
    meta = {"source": "s", "machine": {"cpu": "A"}}
    np.savez(x, meta=np.array(json.dumps(meta)), z=np.arange(4.0))
    np.savez(y, meta=np.array(json.dumps({**meta, "machine": {"cpu": "B"}})), z=np.arange(4.0))
    assert digests.digest(x) == digests.digest(y)
    np.savez(y, meta=np.array(json.dumps(meta)), z=np.arange(4.0) + 1e-16 * np.arange(4.0) + np.r_[0, 0, 0, 4e-16])
    assert digests.digest(x) != digests.digest(y)
    assert digests.differences({"p": "1", "q": "2"}, {"q": "3", "r": "4"}) == [
        "missing: p",
        "not expected: r",
        "differs: q",
    ]


def test_the_provenance_line_names_the_arithmetic():
    prov = {"dataset_source": "simulated", "config_name": "default", "config_sha256": "abcdef123456"}
    line = describe({**prov, "arithmetic": "reproducible (fp32, AVX2)"})
    assert line == "SIMULATED data · config default (abcdef…) · arithmetic reproducible (fp32, AVX2)"


def test_shared_run_records_and_names_its_arithmetic(shared_run):
    table = (shared_run / "results" / "tables" / "table2_transfer.md").read_text()
    assert table.rstrip().endswith("arithmetic reproducible (fp32, AVX2)*")
    for path in sorted((shared_run / "results" / "transfer").glob("*/*.json"))[:2]:
        data = json.loads(path.read_text())
        assert data["arithmetic"]["mode"] == "reproducible"
        assert data["arithmetic"]["precision"] == "fp32" and data["arithmetic"]["code_path"] == "AVX2"
        assert data["arithmetic"]["pins"] == arithmetic.PINS
        assert data["params"]["tl"]["precision"] == "fp32"
        assert set(data["machine"]) == {"align", "classify"}
        assert data["machine"]["align"]["cpu"] == arithmetic.cpu_model()


def test_shared_run_gives_the_reproducible_digests(shared_run):
    """The cross-machine check: the same bits as the run that wrote tests/data/reproducible_digests.json."""
    expected = json.loads(DIGESTS.read_text())
    diffs = digests.differences(expected["digests"], digests.digests(shared_run))
    assert not diffs, (
        f"{len(diffs)} of {len(expected['digests'])} result files differ from the reproducible digests "
        f"(written on {expected['cpu']}, ISA {expected['isa']}; this CPU: {arithmetic.cpu_model()}, "
        f"{arithmetic.isa_level(arithmetic.cpu_flags())}): {diffs[:5]}"
    )


@pytest.mark.slow
def test_another_cpu_kind_and_two_threads_give_the_same_bits(shared_run, tmp_path):
    """The tiny run as a machine of another kind would compute it (no AVX-512 anywhere, Zen's
    OpenBLAS kernels) with two threads per job: every result file as the shared run's."""
    # two threads per job through --set-threads: the config (and so its hash, which every
    # provenance line names) stays the shared run's
    two = [f"{rule}=2" for rule in TRAINING_RULES]
    work = tmp_path / "other"
    env = dict(os.environ, **OTHER_CPU_KIND)
    res = run_process(
        [*snakemake_command(work, *SHARED_RUN_CONFIGS), "--cores", "2", "--set-threads", *two],
        capture_output=True,
        text=True,
        env={**env, "PYTHONHASHSEED": "0"},
    )
    assert res.returncode == 0, res.stderr[-3000:]
    expected = digests.digests(shared_run)
    diffs = digests.differences(expected, digests.digests(work))
    assert not diffs, diffs[:5]
    some = json.loads(next((work / "results" / "transfer").glob("*/*.json")).read_text())
    assert some["machine"]["align"]["threads"] == 1  # given two, computed on one


def write_digests(workdir) -> None:
    """Write :data:`DIGESTS` from the finished shared run in ``workdir``."""
    DIGESTS.parent.mkdir(parents=True, exist_ok=True)
    record = {
        "configs": [Path(c).relative_to(ROOT).as_posix() for c in SHARED_RUN_CONFIGS],
        "cpu": arithmetic.cpu_model(),
        "isa": arithmetic.isa_level(arithmetic.cpu_flags()),
        "digests": digests.digests(workdir),
    }
    DIGESTS.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    write_digests(Path(sys.argv[1]))

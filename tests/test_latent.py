"""The latent file: what an alignment job hands the classification jobs."""

import json

import numpy as np
import pytest

from tooltransfer.evaluation import latent
from tooltransfer.evaluation.latent import Latents, merge
from tooltransfer.io.atomic import WriteError
from tooltransfer.io.results import DIGEST, DigestMismatch, arrays_digest, read_intermediate, read_npz, write_npz


def test_round_trip_through_an_npz(tmp_path):
    rng = np.random.default_rng(0)
    lat = Latents({"source": "a", "splits": [{"shared": ["x"], "repeat": 0}]})
    lat.train["tl", 0, "audio"] = (rng.normal(size=(6, 3)), np.arange(6) % 2, np.array([0, 1, 2, -1, -1, 3]))
    lat.train["kema", 1, "force"] = (rng.normal(size=(4, 2)), np.zeros(4, int), np.arange(4))
    lat.test["kema_aligned", 1, "force"] = rng.normal(size=(2, 2))
    write_npz(tmp_path / "l.npz", **lat.to_arrays())
    back = Latents.from_arrays(read_npz(tmp_path / "l.npz"))
    assert back.meta == dict(lat.meta, format=latent.FORMAT)
    assert set(back.train) == set(lat.train) and set(back.test) == set(lat.test)
    for k, (X, y, t) in lat.train.items():
        for a, b in zip(back.train[k], (X, y, t)):
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(back.test["kema_aligned", 1, "force"], lat.test["kema_aligned", 1, "force"])


def test_malformed_files_name_the_file():
    with pytest.raises(ValueError, match="f.npz: no 'meta' entry"):
        Latents.from_arrays({}, where="f.npz")
    with pytest.raises(ValueError, match="f.npz: latent format 7"):
        Latents.from_arrays({"meta": np.array(json.dumps({"format": 7}))}, where="f.npz")
    meta = np.array(json.dumps({"format": latent.FORMAT}))
    with pytest.raises(ValueError, match="lacks labels or trials of its 3 rows"):
        Latents.from_arrays(
            {"meta": meta, "train__tl__0__audio__X": np.zeros((3, 2)), "train__tl__0__audio__y": np.zeros(2)},
            where="f.npz",
        )
    with pytest.raises(ValueError, match="unexpected entry 'junk'"):
        Latents.from_arrays({"meta": meta, "junk": np.zeros(1)}, where="f.npz")


def _latent_file(path):
    rng = np.random.default_rng(1)
    lat = Latents({"source": "a"})
    lat.train["tl", 0, "audio"] = (rng.normal(size=(6, 3)), np.arange(6) % 2, np.arange(6))
    lat.test["tl_aligned", 0, "audio"] = rng.normal(size=(4, 3))
    write_npz(path, **lat.to_arrays())
    return path


def test_a_truncated_latent_file_is_named(tmp_path):
    path = _latent_file(tmp_path / "l.npz")
    path.write_bytes(path.read_bytes()[:300])
    with pytest.raises(ValueError) as err:
        read_intermediate(path)
    assert str(err.value).startswith(f"{path}: not a readable .npz file (")


def test_latent_rows_altered_after_their_job_are_refused_and_removed(tmp_path):
    path = _latent_file(tmp_path / "l.npz")
    arrays = dict(np.load(path))
    arrays["train__tl__0__audio__X"][2] = np.random.default_rng(9).normal(size=3)  # a valid file, other rows
    np.savez(path, **arrays)
    actual = arrays_digest({k: v for k, v in arrays.items() if k != DIGEST})
    with pytest.raises(DigestMismatch) as err:
        read_intermediate(path)
    assert str(err.value) == (
        f"{path}: content differs from what its job wrote (sha256 {actual}, recorded {arrays[DIGEST]}); "
        "removed: the next run recomputes it"
    )
    assert not path.exists()  # so that the next run plans its alignment again
    np.savez(path, **{k: v for k, v in arrays.items() if k != DIGEST})
    with pytest.raises(DigestMismatch, match=r"l.npz: no 'sha256' entry: not written by this workflow's step"):
        read_intermediate(path)


def test_non_finite_latent_rows_name_the_file(tmp_path):
    path = tmp_path / "l.npz"
    lat = Latents({"source": "a"})
    lat.test["tl_aligned", 0, "audio"] = np.array([[0.0, np.nan], [1.0, 2.0]])
    write_npz(path, **lat.to_arrays())
    with pytest.raises(ValueError) as err:
        Latents.from_arrays(read_intermediate(path), where=str(path))
    assert str(err.value) == f"{path}: test__tl_aligned__0__audio__X: 1 NaN/inf values"


def test_a_full_disk_names_the_file(tmp_path):
    """A write cut short by the system (here a file-size limit, as a full disk or a quota cuts it)."""
    import resource
    import signal

    path = tmp_path / "out" / "l.npz"
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    old = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, hard))
    try:
        with pytest.raises(WriteError) as err:
            write_npz(path, X=np.zeros((100, 100)))
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        signal.signal(signal.SIGXFSZ, old)
    assert str(err.value) == f"{path}: cannot write (File too large)"
    assert list(path.parent.iterdir()) == []  # no temporary left


def test_each_methods_latents_merge_into_one_projections():
    """Two methods' files of one projection merge: rows together, methods in order, config
    sections joined, each method's arithmetic kept; latents of other splits are refused."""
    shared = {"source": "a", "target": "b", "setting": "aug", "splits": [{"shared": ["x"], "repeat": 0}]}
    tl = Latents(
        dict(
            shared,
            methods=["tl"],
            config={"protocol": {"seed": 0}, "tl": {"epochs": 5}},
            arithmetic={"mode": "r", "update": "eager"},
            run_recorded=True,
        )
    )
    kema = Latents(
        dict(
            shared,
            methods=["kema"],
            config={"protocol": {"seed": 0}, "kema": {"mu": 0.5}},
            arithmetic={"mode": "r", "update": None},
            run_recorded=False,
        )
    )
    tl.train["tl", 0, "audio"] = (np.ones((2, 3)), np.arange(2), np.arange(2))
    tl.test["tl", 0, "audio"] = np.ones((1, 3))
    kema.train["kema", 0, "audio"] = (np.zeros((2, 4)), np.arange(2), np.arange(2))
    kema.test["kema", 0, "audio"] = np.zeros((1, 4))
    both = merge([tl, kema], ["tl.npz", "kema.npz"])
    assert both.meta["methods"] == ["tl", "kema"] and set(both.train) == {("tl", 0, "audio"), ("kema", 0, "audio")}
    assert both.meta["config"] == {"protocol": {"seed": 0}, "tl": {"epochs": 5}, "kema": {"mu": 0.5}}
    assert (
        both.meta["by_method"]["tl"]["arithmetic"]["update"] == "eager"
        and both.meta["by_method"]["kema"]["run_recorded"] is False
    )
    other = Latents(dict(kema.meta, splits=[{"shared": ["y"], "repeat": 0}]), kema.train, kema.test)
    with pytest.raises(ValueError, match=r"^kema.npz: aligned on other splits than tl.npz"):
        merge([tl, other], ["tl.npz", "kema.npz"])
    with pytest.raises(ValueError, match=r"^again.npz: holds rows of 'tl', as tl.npz does"):
        merge([tl, tl], ["tl.npz", "again.npz"])

import builtins
import io
import os
import pickle
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import write_numpy1_pickle

from tooltransfer.io.safe_pickle import UnsafePickleError, safe_load, safe_loads
from tooltransfer.vocabulary import BEHAVIORS, OBJECTS


def _metadata_shape():
    """A pickle of the released ``dataset_metadata.bin``'s shape: per behavior the object and
    trial names (sets) and per modality the frame count, a shape tuple and min/max arrays."""
    rng = np.random.default_rng(0)
    return {
        behavior: {
            "objects": set(OBJECTS),
            "trials": {f"trial-{i}" for i in range(10)},
            "modalities": {
                modality: {"avg_frames": 6283, "shape": (dim,), "min": -rng.random(dim), "max": 2.5 + rng.random(dim)}
                for modality, dim in (("audio", 60), ("effort", 6), ("force", 3))
            },
        }
        for behavior in BEHAVIORS
    }


def test_loads_numpy1_pickles_of_the_released_metadata_shape(tmp_path):
    meta = _metadata_shape()
    path = write_numpy1_pickle(meta, tmp_path / "dataset_metadata.bin")  # protocol 4, as released
    raw = path.read_bytes()
    assert b"numpy.core.multiarray" in raw and b"numpy._core" not in raw  # numpy 1.x names
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no DeprecationWarning from the numpy.core alias
        got = safe_load(path)
    assert sorted(got) == sorted(BEHAVIORS)
    b = got["2-stirring-slow"]
    assert isinstance(b["objects"], set) and len(b["objects"]) == 15
    assert b["trials"] == {f"trial-{i}" for i in range(10)}
    eff = b["modalities"]["effort"]
    assert eff["avg_frames"] == 6283 and eff["shape"] == (6,)
    assert isinstance(eff["min"], np.ndarray) and eff["min"].shape == (6,) and eff["max"].dtype == np.float64
    np.testing.assert_array_equal(eff["max"], meta["2-stirring-slow"]["modalities"]["effort"]["max"])


@pytest.mark.parametrize("protocol", [2, 3, 4, 5])
def test_loads_numpy1_pickles_of_the_released_features_shape(tmp_path, protocol):
    data = _released_shape()
    path = write_numpy1_pickle(data, tmp_path / "d.bin", protocol=protocol)
    assert b"numpy._core" not in path.read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = safe_load(path)
    eff = got["2-stirring-slow"]["metal-scissor"]["effort"]["salt"]["X"]
    assert eff.dtype == np.float32
    np.testing.assert_array_equal(eff, data["2-stirring-slow"]["metal-scissor"]["effort"]["salt"]["X"])
    assert got["extras"][:6] == data["extras"][:6]


def _released_shape():
    rng = np.random.default_rng(0)
    return {
        "2-stirring-slow": {
            "metal-scissor": {
                "audio": {"salt": {"X": rng.normal(size=(10, 100)), "Y": np.full((10, 1), 9)}},
                "effort": {"salt": {"X": rng.normal(size=(10, 60)).astype(np.float32), "Y": np.full((10, 1), 9)}},
            }
        },
        "extras": [
            np.float32(1.5),
            np.int64(3),
            np.bool_(True),
            complex(1, 2),
            frozenset({1}),
            {2, 3},
            np.array(["a", "bc"]),
            np.arange(6).reshape(2, 3).T,
            slice(1, 2),
        ],
    }


@pytest.mark.parametrize("protocol", [2, 3, 4, 5])
def test_loads_numpy2_pickles_of_the_released_shape(tmp_path, protocol):
    data = _released_shape()
    p = tmp_path / "d.bin"
    p.write_bytes(pickle.dumps(data, protocol=protocol))
    got = safe_load(p)
    x = got["2-stirring-slow"]["metal-scissor"]["audio"]["salt"]["X"]
    np.testing.assert_array_equal(x, data["2-stirring-slow"]["metal-scissor"]["audio"]["salt"]["X"])
    eff = got["2-stirring-slow"]["metal-scissor"]["effort"]["salt"]["X"]
    assert eff.dtype == np.float32
    assert got["extras"][:6] == data["extras"][:6]
    np.testing.assert_array_equal(got["extras"][6], ["a", "bc"])
    np.testing.assert_array_equal(got["extras"][7], np.arange(6).reshape(2, 3).T)
    assert got["extras"][8] == slice(1, 2)
    with open(p, "rb") as fh:  # a file object works too
        assert safe_load(fh)["extras"][1] == 3


class _Payload:
    """Pickles as ``func(*args)``: what a malicious file would run on load."""

    def __init__(self, func, *args):
        self.func, self.args = func, args

    def __reduce__(self):
        return self.func, self.args


def _payloads(marker: Path):
    touch = f"touch {marker}"
    return {
        "os.system": _Payload(os.system, touch),
        "subprocess.call": _Payload(subprocess.call, ["touch", str(marker)]),
        "builtins.eval": _Payload(builtins.eval, f"open({str(marker)!r}, 'w').close()"),
        "builtins.exec": _Payload(builtins.exec, f"open({str(marker)!r}, 'w').close()"),
        "builtins.getattr": _Payload(getattr, _Payload(builtins.__import__, "os"), "system"),
        "builtins.open": _Payload(builtins.open, str(marker), "w"),
    }


@pytest.mark.parametrize(
    "kind", ["os.system", "subprocess.call", "builtins.eval", "builtins.exec", "builtins.getattr", "builtins.open"]
)
def test_refuses_code_execution_and_runs_nothing(tmp_path, kind):
    marker = tmp_path / "pwned"
    payload = _payloads(marker)[kind]
    # buried inside data of the released shape, after legitimate arrays
    evil = {"2-stirring-slow": {"metal-scissor": {"audio": {"salt": {"X": np.zeros((10, 2)), "Y": payload}}}}}
    p = tmp_path / "evil.bin"
    p.write_bytes(pickle.dumps(evil, protocol=4))
    expected = {"os.system": r"(os|posix)\.system", "builtins.open": r"io\.open"}.get(kind, kind.replace(".", r"\."))
    with pytest.raises(UnsafePickleError, match=rf"^{p}: refused global {expected} "):
        safe_load(p)
    assert not marker.exists()
    # sanity: the same bytes really would run the payload under plain pickle
    if kind in ("builtins.eval", "builtins.open"):
        pickle.loads(p.read_bytes())
        assert marker.exists()


def test_refuses_classes_and_copyreg(tmp_path):
    with pytest.raises(UnsafePickleError, match=r"refused global collections\.OrderedDict"):
        safe_loads(pickle.dumps(__import__("collections").OrderedDict(a=1)), name="od.bin")
    with pytest.raises(UnsafePickleError, match=r"^od\.bin: refused global numpy\.ma\.core"):
        safe_loads(pickle.dumps(np.ma.masked_array([1, 2], mask=[0, 1])), name="od.bin")
    with pytest.raises(UnsafePickleError, match=r"refused global numpy\.load"):
        safe_loads(pickle.dumps(_Payload(np.load, "x.npy")))
    with pytest.raises(UnsafePickleError, match="refused _codecs.encode with encoding 'rot13'"):
        safe_loads(pickle.dumps(_Payload(__import__("_codecs").encode, "abc", "rot13"), protocol=2))


def test_unsafe_error_is_an_unpickling_error():
    assert issubclass(UnsafePickleError, pickle.UnpicklingError)


def test_corrupt_and_missing_files_name_the_file(tmp_path):
    p = tmp_path / "cut.bin"
    p.write_bytes(pickle.dumps(_released_shape(), protocol=4)[:200])
    with pytest.raises(pickle.UnpicklingError, match=rf"^{p}: not a readable pickle"):
        safe_load(p)
    with pytest.raises(pickle.UnpicklingError, match="nope.bin: cannot open"):
        safe_load(tmp_path / "nope.bin")
    with pytest.raises(pickle.UnpicklingError, match=r"<pickle stream>: not a readable pickle"):
        safe_load(io.BytesIO(b"garbage"))


def test_a_pickle_with_trailing_bytes_is_refused(tmp_path):
    path = tmp_path / "dataset.bin"
    path.write_bytes(pickle.dumps({"a": np.zeros(3)}, protocol=4) + b"junk!")
    with pytest.raises(pickle.UnpicklingError) as err:
        safe_load(path)
    assert str(err.value) == f"{path}: not a readable pickle of numpy data (5 bytes after the pickle's end (STOP))"

import pickle
import re

import numpy as np
import pytest

from tooltransfer import vocabulary
from tooltransfer.io import store
from tooltransfer.io.safe_pickle import UnsafePickleError

B, T = "2-stirring-slow", "metal-scissor"


def _context(objects=("salt", "cane-sugar", "water"), n=3, seed=0):
    rng = np.random.default_rng(seed)
    obj = np.repeat(objects, n)
    trial = np.tile(np.arange(n), len(objects))
    X = {"audio": rng.normal(size=(obj.size, 100)), "effort": rng.normal(size=(obj.size, 60))}
    return X, obj, trial


# --------------------------------------------------------------------------------- npz store
def test_save_load_round_trip_sorted_rows(tmp_path):
    X, obj, trial = _context()
    order = np.random.default_rng(1).permutation(obj.size)  # handed over shuffled
    p = tmp_path / "features" / T / f"{B}.npz"
    store.save_context(p, {m: x[order] for m, x in X.items()}, obj[order], trial[order])
    assert [q.name for q in p.parent.iterdir()] == [p.name]  # no temp file left behind
    with np.load(p, allow_pickle=False) as z:
        assert sorted(z.files) == ["X_audio", "X_effort", "object", "trial"]
    data = store.load_context(p)
    assert list(data.object) == ["cane-sugar"] * 3 + ["salt"] * 3 + ["water"] * 3
    assert list(data.trial) == [0, 1, 2] * 3
    assert list(data.y) == [0] * 3 + [9] * 3 + [12] * 3
    assert data.modalities == ("audio", "effort")
    assert data.X["audio"].dtype == np.float64 and data.X["effort"].shape == (9, 60)
    # each row travelled with its object and trial
    src = {(o, t): X["audio"][i] for i, (o, t) in enumerate(zip(obj, trial))}
    for i, (o, t) in enumerate(zip(data.object, data.trial)):
        np.testing.assert_array_equal(data.X["audio"][i], src[(o, t)])


def test_save_rejects_bad_input(tmp_path):
    X, obj, trial = _context()
    with pytest.raises(ValueError, match=r"a\.npz: X\['effort'\] must be 2-D with 9 rows, got shape \(8, 60\)"):
        store.save_context(tmp_path / "a.npz", {"audio": X["audio"], "effort": X["effort"][:8]}, obj, trial)
    with pytest.raises(ValueError, match="a.npz: unknown object 'sand'"):
        store.save_context(tmp_path / "a.npz", X, np.where(obj == "salt", "sand", obj), trial)
    with pytest.raises(ValueError, match="unknown modality 'torque'"):
        store.save_context(tmp_path / "a.npz", {"torque": X["audio"]}, obj, trial)
    with pytest.raises(ValueError, match="a.npz: object 'cane-sugar' trial 0 appears twice"):
        store.save_context(tmp_path / "a.npz", X, obj, np.where(trial == 1, 0, trial))
    assert not list(tmp_path.iterdir())


def test_load_context_errors_name_the_file(tmp_path):
    p = tmp_path / "a.npz"
    np.savez(p, X_audio=np.zeros((2, 3)), object=np.array(["salt", "salt"]))
    with pytest.raises(ValueError, match=rf"{re.escape(str(p))}: missing array 'trial'"):
        store.load_context(p)
    np.savez(p, X_audio=np.zeros((2, 3)), object=np.array(["salt", "salt"]), trial=np.array([1, 0]))
    with pytest.raises(ValueError, match=r"a\.npz: rows not sorted by \(object, trial\)"):
        store.load_context(p)
    np.savez(p, X_audio=np.zeros((3, 3)), object=np.array(["salt", "salt"]), trial=np.array([0, 1]))
    with pytest.raises(ValueError, match=r"a\.npz: X\['audio'\] must be 2-D with 2 rows"):
        store.load_context(p)
    p.write_bytes(b"junk")
    with pytest.raises(ValueError, match=r"a\.npz: not a feature store"):
        store.load_context(p)
    with pytest.raises(ValueError, match=r"b\.npz: feature store not found"):
        store.load_context(tmp_path / "b.npz")


# ------------------------------------------------------------------------- released pickle
def _released(n=10):
    rng = np.random.default_rng(0)
    ds = {}
    for b in ("2-stirring-slow", "6-poke"):
        for t in ("metal-scissor", "wooden-fork"):
            for m, d in (("audio", 100), ("effort", 60), ("force", 30)):
                for o in ("water", "cane-sugar"):
                    ds.setdefault(b, {}).setdefault(t, {}).setdefault(m, {})[o] = {
                        "X": rng.normal(size=(n, d)),
                        "Y": np.full((n, 1), vocabulary.OBJECTS.index(o)),
                    }
    return ds


def test_discretized_to_contexts_of_the_released_shape(tmp_path):
    ds = _released()
    p = tmp_path / "dataset_discretized.bin"
    p.write_bytes(pickle.dumps(ds, protocol=4))
    ctx = store.discretized_to_contexts(store.read_discretized(p))
    assert list(ctx) == [(T, B), (T, "6-poke"), ("wooden-fork", B), ("wooden-fork", "6-poke")]
    c = ctx[("wooden-fork", "6-poke")]
    assert c.modalities == ("audio", "effort", "force")
    assert list(c.object) == ["cane-sugar"] * 10 + ["water"] * 10  # sorted by object index
    assert list(c.trial) == list(range(10)) * 2
    assert list(c.y) == [0] * 10 + [12] * 10
    np.testing.assert_array_equal(c.X["force"][10:], ds["6-poke"]["wooden-fork"]["force"]["water"]["X"])
    assert c.X["audio"].shape == (20, 100)


def test_discretized_accepts_subsets_flat_labels_and_any_dim():
    ds = {"3-stirring-fast": {"plastic-knife": {"effort": {"salt": {"X": np.ones((4, 7)), "Y": np.full(4, 9)}}}}}
    c = store.discretized_to_contexts(ds)[("plastic-knife", "3-stirring-fast")]
    assert c.modalities == ("effort",) and c.X["effort"].shape == (4, 7)
    assert list(c.trial) == [0, 1, 2, 3]


@pytest.mark.parametrize(
    "mutate, message",
    [
        (
            lambda d: d[B][T]["audio"]["salt"].__setitem__("X", np.zeros(10)),
            "dataset['2-stirring-slow']['metal-scissor']['audio']['salt']['X']: expected 2-D array, got shape (10,)",
        ),
        (
            lambda d: d[B][T]["audio"]["salt"].__setitem__("Y", np.full((10, 1), 3)),
            "dataset['2-stirring-slow']['metal-scissor']['audio']['salt']['Y']: expected every label 9",
        ),
        (
            lambda d: d[B][T]["audio"]["salt"].__setitem__("Y", np.full((9, 1), 9)),
            "['salt']['Y']: expected shape (10, 1) or (10,), got (9, 1)",
        ),
        (
            lambda d: d[B][T]["audio"]["water"].__setitem__("X", np.zeros((10, 99))),
            "['audio']['water']['X']: 99 columns, but 'salt' has 100",
        ),
        (
            lambda d: d[B][T]["effort"].__setitem__("salt", {"X": np.zeros((9, 60)), "Y": np.full((9, 1), 9)}),
            "['effort']['salt']['X']: 9 trials, but 'audio' has 10",
        ),
        (
            lambda d: d[B][T]["effort"].pop("water"),
            "dataset['2-stirring-slow']['metal-scissor']: modalities 'audio' and 'effort' hold different objects",
        ),
        (
            lambda d: d[B][T]["audio"].__setitem__("sand", d[B][T]["audio"]["salt"]),
            "dataset['2-stirring-slow']['metal-scissor']['audio']['sand']: unknown object 'sand'",
        ),
        (
            lambda d: d[B][T].__setitem__("torque", d[B][T]["audio"]),
            "dataset['2-stirring-slow']['metal-scissor']['torque']: unknown modality 'torque'",
        ),
        (lambda d: d[B].__setitem__("spork", d[B][T]), "dataset['2-stirring-slow']['spork']: unknown tool 'spork'"),
        (lambda d: d.__setitem__("7-shake", d[B]), "dataset['7-shake']: unknown behavior '7-shake'"),
        (
            lambda d: d[B][T]["audio"].__setitem__("salt", np.zeros(3)),
            "dataset['2-stirring-slow']['metal-scissor']['audio']['salt']: expected a dict with 'X' and 'Y'",
        ),
        (lambda d: d[B][T]["audio"]["salt"]["X"].__setitem__((0, 0), np.nan), "['X']: expected finite numbers"),
    ],
)
def test_discretized_validation_names_the_key_path(mutate, message):
    ds = {
        B: {
            T: {
                m: {
                    o: {"X": np.zeros((10, d)), "Y": np.full((10, 1), vocabulary.OBJECTS.index(o))}
                    for o in ("salt", "water")
                }
                for m, d in (("audio", 100), ("effort", 60))
            }
        }
    }
    mutate(ds)
    with pytest.raises(ValueError) as err:
        store.discretized_to_contexts(ds)
    assert message in str(err.value)


def test_write_discretized_round_trip(tmp_path):
    X, obj, trial = _context(n=4)
    shuffled = np.random.default_rng(2).permutation(obj.size)
    contexts = {(T, B): store.ContextData({m: x[shuffled] for m, x in X.items()}, obj[shuffled], trial[shuffled])}
    p = tmp_path / "out" / "dataset_discretized.bin"
    store.write_discretized(p, contexts)
    ds = store.read_discretized(p)  # readable by the safe loader
    entry = ds[B][T]["effort"]["salt"]
    assert entry["Y"].shape == (4, 1) and entry["Y"].dtype.kind == "i" and (entry["Y"] == 9).all()
    np.testing.assert_array_equal(entry["X"], X["effort"][:4])  # trials in order
    back = store.discretized_to_contexts(ds)[(T, B)]
    ref = store.ContextData(X, obj, trial)
    order = np.lexsort((ref.trial, ref.y))
    np.testing.assert_array_equal(back.X["audio"], ref.X["audio"][order])
    assert list(back.object) == list(ref.object[order])


def test_read_discretized_refuses_code(tmp_path):
    class Evil:
        def __reduce__(self):
            import os

            return os.system, ("true",)

    p = tmp_path / "d.bin"
    p.write_bytes(pickle.dumps({B: Evil()}))
    with pytest.raises(UnsafePickleError, match="refused global"):
        store.read_discretized(p)
    p.write_bytes(pickle.dumps([1, 2]))
    with pytest.raises(ValueError, match=r"d\.bin: expected a dict"):
        store.read_discretized(p)

"""The latent file: what an alignment job hands the classification jobs."""

import json

import numpy as np
import pytest

from tooltransfer.io.results import read_npz, write_npz
from tooltransfer.latent import Latents


def test_round_trip_through_an_npz(tmp_path):
    rng = np.random.default_rng(0)
    lat = Latents({"source": "a", "splits": [{"shared": ["x"], "repeat": 0}]})
    lat.train["tl", 0, "audio"] = (rng.normal(size=(6, 3)), np.arange(6) % 2, np.array([0, 1, 2, -1, -1, 3]))
    lat.train["kema", 1, "force"] = (rng.normal(size=(4, 2)), np.zeros(4, int), np.arange(4))
    lat.test["kema_aligned", 1, "force"] = rng.normal(size=(2, 2))
    write_npz(tmp_path / "l.npz", **lat.to_arrays())
    back = Latents.from_arrays(read_npz(tmp_path / "l.npz"))
    assert back.meta == dict(lat.meta, format=1)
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
    meta = np.array(json.dumps({"format": 1}))
    with pytest.raises(ValueError, match="lacks labels or trials of its 3 rows"):
        Latents.from_arrays(
            {"meta": meta, "train__tl__0__audio__X": np.zeros((3, 2)), "train__tl__0__audio__y": np.zeros(2)},
            where="f.npz",
        )
    with pytest.raises(ValueError, match="unexpected entry 'junk'"):
        Latents.from_arrays({"meta": meta, "junk": np.zeros(1)}, where="f.npz")

import numpy as np
import pytest

from tooltransfer.layout import OBJECTS
from tooltransfer.splits import projection_splits, stable_seed, trial_folds


def test_trial_folds_are_contiguous_and_cover_every_trial_once():
    folds = trial_folds(range(10), 5)
    assert [f.tolist() for f in folds] == [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9]]
    with pytest.raises(ValueError, match="protocol.folds"):
        trial_folds(range(4), 5)


def test_projection_splits_are_seeded_disjoint_and_complete():
    kw = dict(repeats=10, n_shared=10, n_folds=5, seed=0)
    a = projection_splits("a_1-x", "b_1-x", OBJECTS, range(10), **kw)
    b = projection_splits("a_1-x", "b_1-x", OBJECTS, range(10), **kw)
    assert a == b
    c = projection_splits("a_1-x", "c_1-x", OBJECTS, range(10), **kw)
    assert [s.shared for s in a] != [s.shared for s in c]
    for s in a:
        assert len(s.shared) == 10 and len(s.novel) == 5
        assert set(s.shared).isdisjoint(s.novel) and set(s.shared) | set(s.novel) == set(OBJECTS)
        assert len(s.train_trials) == 8 and len(s.test_trials) == 2
        assert set(s.train_trials).isdisjoint(s.test_trials)
        assert s.test_trials[1] == s.test_trials[0] + 1 and s.test_trials[0] % 2 == 0
    # repeats differ from one another
    assert len({s.novel for s in a}) > 1


def test_shared_objects_must_leave_novel_ones():
    with pytest.raises(ValueError, match="protocol.shared_objects"):
        projection_splits("a_1-x", "b_1-x", OBJECTS[:5], range(10), repeats=1, n_shared=5, n_folds=5, seed=0)


def test_stable_seed_is_stable_and_sensitive():
    assert stable_seed("x", 1) == stable_seed("x", 1)
    assert stable_seed("x", 1) != stable_seed("x", 2)
    assert stable_seed("ab", "c") != stable_seed("a", "bc")
    assert 0 <= stable_seed("x") < 2**63
    # the definition: first 8 bytes (little-endian) of sha256 of the \x1f-joined parts, >> 1
    import hashlib

    digest = hashlib.sha256(b"split\x1f0\x1fa\x1fb\x1f0").digest()
    assert stable_seed("split", 0, "a", "b", 0) == int.from_bytes(digest[:8], "little") >> 1

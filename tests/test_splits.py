import pytest

from tooltransfer.evaluation.splits import projection_splits, stable_seed, trial_folds
from tooltransfer.vocabulary import OBJECTS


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


def test_released_splits_are_the_ten_folds_of_the_data_file():
    import yaml

    from tooltransfer.evaluation.splits import RELEASED_SPLITS, released_object_splits

    folds = released_object_splits()
    raw = yaml.safe_load(RELEASED_SPLITS.read_text())
    assert len(folds) == 10
    for r, (shared, novel) in enumerate(folds):
        assert list(shared) == raw[f"fold_{r}"]["train"] and list(novel) == raw[f"fold_{r}"]["test"]
        assert len(shared) == 10 and len(novel) == 5 and set(shared) | set(novel) == set(OBJECTS)
    # fold 0 as released: the novel objects of repeat 0
    assert set(folds[0][1]) == {"plastic-bead", "metal-nut-bolt", "kidney-bean", "chia-seed", "water"}


def test_released_repeat_r_is_fold_r_for_every_projection_with_the_seeded_trial_fold():
    from tooltransfer.evaluation.splits import released_object_splits

    kw = dict(repeats=10, n_shared=10, n_folds=5, seed=0)
    a = projection_splits("a_1-x", "b_1-x", OBJECTS, range(10), object_splits="released", **kw)
    b = projection_splits("c_1-x", "d_1-x", OBJECTS, range(10), object_splits="released", **kw)
    seeded = projection_splits("a_1-x", "b_1-x", OBJECTS, range(10), **kw)
    for r, (s, fold) in enumerate(zip(a, released_object_splits())):
        assert s.object_fold == r and s.as_dict()["object_fold"] == r
        assert set(s.shared) == set(fold[0]) and set(s.novel) == set(fold[1])
        assert list(s.novel) == sorted(s.novel, key=OBJECTS.index)  # vocabulary order, like seeded
        assert (s.shared, s.novel) == (b[r].shared, b[r].novel)  # the same for every projection
        assert s.test_trials == seeded[r].test_trials  # the trial fold does not depend on the kind
    assert all(s.object_fold is None for s in seeded)
    with pytest.raises(ValueError, match="protocol.object_splits"):
        projection_splits("a_1-x", "b_1-x", OBJECTS, range(10), object_splits="fixed", **kw)


def test_released_splits_fall_back_to_seeded_where_they_cannot_apply():
    from tooltransfer.evaluation.splits import object_splits_problem, object_splits_used

    assert object_splits_used("released", OBJECTS, 10, 10) == ("released", None)
    assert object_splits_used("seeded", OBJECTS[:5], 3, 2) == ("seeded", None)
    for objects, n_shared, repeats, why in (
        (OBJECTS[:5], 3, 2, "5 objects are not the 15"),
        (OBJECTS, 9, 2, "shared_objects = 9"),
        (OBJECTS, 10, 11, "repeats = 11 exceeds the 10"),
    ):
        assert why in object_splits_problem(objects, n_shared, repeats)
        kind, line = object_splits_used("released", objects, n_shared, repeats)
        assert kind == "seeded" and line.startswith("protocol.object_splits:") and why in line
    with pytest.raises(ValueError, match="cannot apply"):
        projection_splits(
            "a_1-x", "b_1-x", OBJECTS[:5], range(4), repeats=2, n_shared=3, n_folds=2, seed=0, object_splits="released"
        )


def test_a_bad_splits_file_is_refused_naming_it(tmp_path):
    from tooltransfer.evaluation.splits import released_object_splits

    bad = tmp_path / "splits.yaml"
    bad.write_text("fold_0: {train: [salt, water], test: [water]}\n")
    with pytest.raises(ValueError, match="splits.yaml: fold_0 repeats an object"):
        released_object_splits(bad)
    bad.write_text("fold_0: {train: [salt], test: [water]}\nfold_1: {train: [salt], test: [wheat]}\n")
    with pytest.raises(ValueError, match="fold_1 covers other objects"):
        released_object_splits(bad)
    bad.write_text("fold_1: {train: [salt], test: [water]}\n")
    with pytest.raises(ValueError, match="fold_0 is missing"):
        released_object_splits(bad)


def test_per_modality_trial_folds_are_drawn_per_repeat_and_modality():
    from tooltransfer.evaluation.splits import Split

    trials, mods = list(range(10)), ("audio", "effort", "force")
    kw = dict(repeats=10, n_shared=10, n_folds=5, seed=0)
    one = projection_splits("a", "b", OBJECTS, trials, **kw)
    per = projection_splits("a", "b", OBJECTS, trials, trial_fold="per_modality", modalities=mods, **kw)
    assert all(s.modality_folds == () for s in one)
    for a, b in zip(one, per):
        assert (a.shared, a.novel) == (b.shared, b.novel)  # the objects do not depend on the trial fold
        assert [m for m, _, _ in b.modality_folds] == list(mods)
        for m, train, test in b.modality_folds:
            assert len(test) == 2 and test[1] == test[0] + 1 and test[0] % 2 == 0  # a contiguous fold
            assert sorted(train + test) == trials
            assert b.for_modality(m).test_trials == test and b.for_modality(m).modality_folds == ()
        assert (b.train_trials, b.test_trials) == b.modality_folds[0][1:]  # the first modality's
        assert Split.from_dict(b.as_dict()) == b and "modality_folds" not in a.as_dict()
        assert a.for_modality("force") is a
        with pytest.raises(ValueError, match="no trial fold for modality 'gripper'"):
            b.for_modality("gripper")
    # the modalities' folds differ somewhere (15 of 30 draws would agree with one fold by chance)
    assert any(len({test for _, _, test in b.modality_folds}) > 1 for b in per)
    again = projection_splits("a", "b", OBJECTS, trials, trial_fold="per_modality", modalities=mods, **kw)
    assert again == per
    with pytest.raises(ValueError, match="protocol.trial_fold: 'per_trial' is not one of per_repeat, per_modality"):
        projection_splits("a", "b", OBJECTS, trials, trial_fold="per_trial", **kw)
    with pytest.raises(ValueError, match="needs the modalities"):
        projection_splits("a", "b", OBJECTS, trials, trial_fold="per_modality", **kw)

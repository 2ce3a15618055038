"""Splits of one projection: shared/novel objects and the trial fold of every repeat.

Every method, classifier, setting and condition of a projection uses the same splits, so that
their comparisons are paired. The objects come from the authors' ten released folds (repeat r =
fold r, the same for every projection; ``data/released_object_splits.yaml``) or are drawn per
projection and repeat from a seed; the trial fold is always drawn from the seed, once per repeat
(``per_repeat``: every modality of the repeat sees the same test trials) or once per repeat and
modality (``per_modality``, as the authors' harness draws it).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

RELEASED_SPLITS = Path(__file__).resolve().parents[1] / "data" / "released_object_splits.yaml"
OBJECT_SPLITS = ("released", "seeded")
TRIAL_FOLDS = ("per_repeat", "per_modality")


def stable_seed(*parts) -> int:
    """A 63-bit seed from any strings/ints, stable across runs, machines and Python versions."""
    digest = hashlib.sha256("\x1f".join(map(str, parts)).encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def trial_folds(trials, n_folds: int) -> list[np.ndarray]:
    """Contiguous folds of the sorted trials (trials 0-1, 2-3, … for 10 trials and 5 folds)."""
    trials = np.sort(np.unique(np.asarray(trials)))
    if n_folds > len(trials):
        raise ValueError(f"protocol.folds = {n_folds} exceeds the {len(trials)} trials available")
    return [np.asarray(f) for f in np.array_split(trials, n_folds)]


@dataclass(frozen=True)
class Split:
    """One repeat of a projection."""

    repeat: int
    seed: int
    shared: tuple[str, ...]
    novel: tuple[str, ...]
    train_trials: tuple[int, ...]
    test_trials: tuple[int, ...]
    object_fold: int | None = None  # the released fold of the objects; None: seeded
    #: per_modality trial folds: ((modality, train_trials, test_trials), ...); empty: one fold
    #: (``train_trials`` / ``test_trials``) for every modality. With them, those two fields
    #: are the first modality's.
    modality_folds: tuple = ()

    def for_modality(self, modality: str) -> Split:
        """This split with ``modality``'s own trial fold (itself when it has one fold)."""
        for m, train, test in self.modality_folds:
            if m == modality:
                return replace(self, train_trials=tuple(train), test_trials=tuple(test), modality_folds=())
        if self.modality_folds:
            raise ValueError(f"split of repeat {self.repeat}: no trial fold for modality {modality!r}")
        return self

    def as_dict(self) -> dict:
        out = {
            "repeat": self.repeat,
            "seed": self.seed,
            "shared": list(self.shared),
            "novel": list(self.novel),
            "train_trials": list(self.train_trials),
            "test_trials": list(self.test_trials),
            "object_fold": self.object_fold,
        }
        if self.modality_folds:
            out["modality_folds"] = {m: {"train": list(tr), "test": list(te)} for m, tr, te in self.modality_folds}
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Split:
        """The split :meth:`as_dict` wrote."""
        data = dict(data)
        folds = data.pop("modality_folds", None) or {}
        kw = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        kw["modality_folds"] = tuple((m, tuple(f["train"]), tuple(f["test"])) for m, f in folds.items())
        return cls(**kw)


@lru_cache(maxsize=4)
def released_object_splits(path=RELEASED_SPLITS) -> tuple[tuple[tuple[str, ...], tuple[str, ...]], ...]:
    """The released folds in order, each ``(shared, novel)``; checked to partition one object set."""
    import yaml

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f"{path}: cannot read the released object splits ({err})") from None
    if not isinstance(data, dict) or not data:
        raise ValueError(f"{path}: expected a mapping fold_0, fold_1, ... of train/test object lists")
    folds, universe = [], None
    for i in range(len(data)):
        fold = data.get(f"fold_{i}")
        if not isinstance(fold, dict) or not all(isinstance(fold.get(k), list) for k in ("train", "test")):
            raise ValueError(f"{path}: fold_{i} is missing or lacks 'train'/'test' object lists")
        shared, novel = tuple(map(str, fold["train"])), tuple(map(str, fold["test"]))
        objects = set(shared) | set(novel)
        if len(objects) != len(shared) + len(novel):
            raise ValueError(f"{path}: fold_{i} repeats an object or shares one between train and test")
        if universe is not None and objects != universe:
            raise ValueError(f"{path}: fold_{i} covers other objects than fold_0")
        universe = objects
        folds.append((shared, novel))
    return tuple(folds)


def object_splits_problem(objects, n_shared: int, repeats: int, folds=None) -> str | None:
    """Why the released object splits cannot serve this run, or None when they can."""
    folds = released_object_splits() if folds is None else folds
    universe = set(folds[0][0]) | set(folds[0][1])
    if set(objects) != universe:
        return f"the run's {len(set(objects))} objects are not the {len(universe)} of the released folds"
    if n_shared != len(folds[0][0]):
        return f"protocol.shared_objects = {n_shared}, the released folds share {len(folds[0][0])}"
    if repeats > len(folds):
        return f"protocol.repeats = {repeats} exceeds the {len(folds)} released folds"
    return None


def object_splits_used(requested: str, objects, n_shared: int, repeats: int) -> tuple[str, str | None]:
    """The object splits a run uses and, when released ones were asked for but cannot apply
    (other objects, another shared count, more repeats than folds), the line saying why."""
    if requested != "released":
        return requested, None
    problem = object_splits_problem(objects, n_shared, repeats)
    if problem is None:
        return "released", None
    return "seeded", f"protocol.object_splits: the released splits cannot apply ({problem}); seeded splits used"


def projection_splits(
    source: str,
    target: str,
    objects,
    trials,
    *,
    repeats: int,
    n_shared: int,
    n_folds: int,
    seed: int,
    object_splits: str = "seeded",
    trial_fold: str = "per_repeat",
    modalities=(),
) -> list[Split]:
    """The ``repeats`` splits of projection ``source -> target``.

    ``object_splits="released"``: repeat r takes the objects of released fold r (raises if
    :func:`object_splits_problem` objects); ``"seeded"``: drawn from the seed. Either way the
    trial fold is drawn from the seed, after the same object permutation, so both kinds of
    split give a repeat the same trial fold. ``trial_fold="per_modality"``: each of
    ``modalities`` draws its own fold instead (seeded by repeat and modality), recorded in
    :attr:`Split.modality_folds`.
    """
    if object_splits not in OBJECT_SPLITS:
        raise ValueError(f"protocol.object_splits: {object_splits!r} is not one of {', '.join(OBJECT_SPLITS)}")
    if trial_fold not in TRIAL_FOLDS:
        raise ValueError(f"protocol.trial_fold: {trial_fold!r} is not one of {', '.join(TRIAL_FOLDS)}")
    if trial_fold == "per_modality" and not modalities:
        raise ValueError("protocol.trial_fold = per_modality needs the modalities to draw a fold for")
    objects = list(objects)
    if object_splits == "released":
        problem = object_splits_problem(objects, n_shared, repeats)
        if problem:
            raise ValueError(f"protocol.object_splits = released cannot apply: {problem}")
    if not 0 < n_shared < len(objects):
        raise ValueError(
            f"protocol.shared_objects = {n_shared} must be between 1 and {len(objects) - 1} "
            f"(the data hold {len(objects)} objects)"
        )
    folds = trial_folds(trials, n_folds)
    all_trials = np.concatenate(folds)
    out = []
    for r in range(repeats):
        s = stable_seed("split", seed, source, target, r)
        rng = np.random.default_rng(s)
        order = rng.permutation(len(objects))
        fold = None
        if object_splits == "released":
            fold = r
            shared, novel = released_object_splits()[r]
        else:
            shared, novel = [objects[i] for i in order[:n_shared]], [objects[i] for i in order[n_shared:]]
        shared = sorted(shared, key=objects.index)
        novel = sorted(novel, key=objects.index)
        test = folds[int(rng.integers(len(folds)))]
        per_modality = ()
        if trial_fold == "per_modality":
            per_modality = tuple(
                (m, *_fold(all_trials, folds, stable_seed("trial-fold", seed, source, target, r, m)))
                for m in modalities
            )
            test = np.asarray(per_modality[0][2])
        train = np.setdiff1d(all_trials, test)
        out.append(
            Split(r, s, tuple(shared), tuple(novel), tuple(map(int, train)), tuple(map(int, test)), fold, per_modality)
        )
    return out


def _fold(all_trials, folds, seed) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(train, test) trials of one fold drawn from ``seed``."""
    test = folds[int(np.random.default_rng(seed).integers(len(folds)))]
    return tuple(map(int, np.setdiff1d(all_trials, test))), tuple(map(int, test))

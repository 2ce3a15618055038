"""Seeded splits of one projection: shared/novel objects and the trial fold.

Every method, classifier, setting and condition of a projection uses the same splits, so that
their comparisons are paired.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np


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

    def as_dict(self) -> dict:
        return {
            "repeat": self.repeat,
            "seed": self.seed,
            "shared": list(self.shared),
            "novel": list(self.novel),
            "train_trials": list(self.train_trials),
            "test_trials": list(self.test_trials),
        }


def projection_splits(
    source: str, target: str, objects, trials, *, repeats: int, n_shared: int, n_folds: int, seed: int
) -> list[Split]:
    """The ``repeats`` seeded splits of projection ``source -> target``."""
    objects = list(objects)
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
        shared = sorted((objects[i] for i in order[:n_shared]), key=objects.index)
        novel = sorted((objects[i] for i in order[n_shared:]), key=objects.index)
        test = folds[int(rng.integers(len(folds)))]
        train = np.setdiff1d(all_trials, test)
        out.append(Split(r, s, tuple(shared), tuple(novel), tuple(map(int, train)), tuple(map(int, test))))
    return out

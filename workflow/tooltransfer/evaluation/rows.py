"""Which rows enter each set of one repeat and modality (docs/protocol.md): the alignment data,
the classifiers' training and test rows (:class:`Rows`), and their augmentation. Which rows is
decided by the :class:`tooltransfer.evaluation.params.ProtocolParams`. Nothing here reads or
writes files.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .augment import augment
from .params import AUGMENTED, ProtocolParams
from .splits import stable_seed


def common_rows(source, target):
    """Objects and trials present in both contexts (in layout order)."""
    objects = [o for o in dict.fromkeys(source.object) if o in set(target.object)]
    trials = sorted(set(source.trial.tolist()) & set(target.trial.tolist()))
    return objects, trials


def _mask(data, objects, trials):
    return np.isin(data.object, list(objects)) & np.isin(data.trial, list(trials))


def _labels(data, objects):
    index = {o: i for i, o in enumerate(objects)}
    return np.array([index.get(o, -1) for o in data.object])


@dataclass
class Rows:
    """Rows of one set: features ``X``, object labels ``y`` and ``trial`` (AUGMENTED for a drawn row)."""

    X: np.ndarray
    y: np.ndarray
    trial: np.ndarray

    def take(self, mask) -> Rows:
        return Rows(self.X[mask], self.y[mask], self.trial[mask])

    def augmented(self, n_extra, rng, ddof, labels=None) -> Rows:
        """These rows followed by ``n_extra`` drawn rows per label (of ``labels``)."""
        X, y = augment(self.X, self.y, n_extra, rng, ddof=ddof, labels=labels)
        return Rows(X, y, np.concatenate([self.trial, np.full(len(y) - len(self.y), AUGMENTED)]))

    def composition(self, objects, spaces=()) -> dict:
        """Per object: its real trials and how many drawn rows; where they were drawn (input
        space before the alignment, latent space after it). For the result file."""
        out = {}
        for i in np.unique(self.y):
            t = self.trial[self.y == i]
            out[objects[int(i)]] = {
                "trials": sorted(int(v) for v in t if v != AUGMENTED),
                "augmented": int(np.sum(t == AUGMENTED)),
            }
        return {"augmented_in": list(spaces), "objects": out}


def alignment_sets(
    source_data,
    target_data,
    split,
    modality,
    *,
    objects,
    trials,
    setting,
    source,
    target,
    params: ProtocolParams,
    repeat: int,
) -> dict:
    """The alignment data of one repeat and modality (input space).

    ``align_source``: every source row of the run's objects and trials; ``align_target``: the
    target's rows of ``split.shared``; both augmented in "aug" as the params say (each draw
    seeded by seed, projection, set, repeat and modality). ``target_novel``: the target's rows of
    the novel objects (KEMA projects them).
    """
    n_align = params.augment_trials if setting == "aug" else 0
    ys, yt = _labels(source_data, objects), _labels(target_data, objects)
    keep_s, keep_t = _mask(source_data, objects, trials), _mask(target_data, objects, trials)

    def rng(*key):
        return np.random.default_rng(stable_seed("augment", params.seed, source, target, *key))

    src_labels = [objects.index(o) for o in split.novel] if params.augment_source == "novel" else None
    shared_t = np.isin(target_data.object, split.shared) & keep_t
    novel_t = np.isin(target_data.object, split.novel)
    return {
        "align_source": _rows(source_data, ys, keep_s, modality).augmented(
            n_align, rng("align-source", repeat, modality), params.augment_ddof, labels=src_labels
        ),
        "align_target": _rows(target_data, yt, shared_t, modality).augmented(
            n_align, rng("align-target", repeat, modality), params.augment_ddof
        ),
        "target_novel": _rows(target_data, yt, novel_t & keep_t, modality),
    }


def classifier_sets(source_data, target_data, split, modality, *, objects) -> dict:
    """The input-space sets of one repeat and modality that the classifiers read.

    ``baseline1`` / ``baseline2``: the baselines' training rows (the novel objects' training
    trials in the target / the source); ``source_train``: the source's real training trials of
    the novel objects; ``target_test``: the target's novel objects' test trials. The trials are
    ``modality``'s fold (:meth:`Split.for_modality`).
    """
    split = split.for_modality(modality)
    ys, yt = _labels(source_data, objects), _labels(target_data, objects)
    novel_s, novel_t = np.isin(source_data.object, split.novel), np.isin(target_data.object, split.novel)
    train_s, train_t = np.isin(source_data.trial, split.train_trials), np.isin(target_data.trial, split.train_trials)
    test_t = np.isin(target_data.trial, split.test_trials)
    return {
        "source_train": _rows(source_data, ys, novel_s & train_s, modality),
        "baseline1": _rows(target_data, yt, novel_t & train_t, modality),
        "baseline2": _rows(source_data, ys, novel_s & train_s, modality),
        "target_test": _rows(target_data, yt, novel_t & test_t, modality),
    }


def repeat_sets(
    source_data,
    target_data,
    split,
    modality,
    *,
    objects,
    trials,
    setting,
    source,
    target,
    params: ProtocolParams,
    repeat: int,
) -> dict:
    """Every input-space set of one repeat and modality: :func:`alignment_sets` and
    :func:`classifier_sets` together."""
    return alignment_sets(
        source_data,
        target_data,
        split,
        modality,
        objects=objects,
        trials=trials,
        setting=setting,
        source=source,
        target=target,
        params=params,
        repeat=repeat,
    ) | classifier_sets(source_data, target_data, split, modality, objects=objects)


def _rows(data, y, mask, modality) -> Rows:
    return Rows(np.asarray(data.X[modality], dtype=np.float64)[mask], y[mask], np.asarray(data.trial)[mask])


def _classifier_rows(train: Rows, n_extra, params, source, target, cond, r, m) -> Rows:
    """A classifier's training rows, augmented from themselves when ``n_extra`` (seeded per set)."""
    rng = np.random.default_rng(stable_seed("augment", params.seed, source, target, "classifier", cond, r, m))
    return train.augmented(n_extra, rng, params.augment_ddof)

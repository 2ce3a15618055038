"""Data augmentation: extra trials drawn per object from a per-dimension Normal."""

from __future__ import annotations

import numpy as np


def augment(X, y, n_extra: int, rng, ddof: int = 0, labels=None):
    """Return ``X, y`` followed by ``n_extra`` synthetic rows per label.

    Each synthetic row of label ``c`` is drawn from Normal(mean, std) per dimension, with the
    mean and std of the rows of ``X`` labelled ``c``. ``labels`` (default: every label of
    ``y``) limits which labels get synthetic rows, in ascending order. Only pass rows the
    consumer may train on.
    """
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    if n_extra == 0:
        return X, y
    rng = np.random.default_rng(rng)
    labels = np.unique(y) if labels is None else np.intersect1d(y, labels)
    extra_X, extra_y = [], []
    for c in labels:
        rows = X[y == c]
        std = rows.std(axis=0, ddof=ddof) if len(rows) > ddof else np.zeros(X.shape[1])
        extra_X.append(rng.normal(rows.mean(axis=0), std, size=(n_extra, X.shape[1])))
        extra_y.append(np.full(n_extra, c, dtype=y.dtype))
    return np.concatenate([X, *extra_X]), np.concatenate([y, *extra_y])

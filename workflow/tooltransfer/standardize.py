"""The per-column input standardisation that TL's encoders and the classifiers share."""

from __future__ import annotations

import numpy as np


def standardizer(X_train: np.ndarray):
    """Per-dimension mean and std of the training rows (a zero std becomes 1)."""
    mean = X_train.mean(axis=0)
    std = X_train.std(axis=0)
    return mean, np.where(std > 0, std, 1.0)

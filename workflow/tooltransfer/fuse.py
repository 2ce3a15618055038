"""Fusion of modalities (protocol §7): class probabilities weighted by training accuracy."""

from __future__ import annotations

import numpy as np


def fuse(probas, weights) -> np.ndarray:
    """Weighted mean of the classifiers' probabilities ``probas[k]`` (n_rows, n_classes).

    Weights of 0 are dropped and the rest normalised to sum to 1; when every weight is 0 the
    result is uniform chance (every class ``1 / n_classes``).
    """
    if len(probas) == 0:
        raise ValueError("probas: no classifier output to fuse")
    if len(weights) != len(probas):
        raise ValueError(f"weights: {len(weights)} weights for {len(probas)} probability arrays")
    P = [np.asarray(p, dtype=np.float64) for p in probas]
    shape = P[0].shape
    if len(shape) != 2 or any(p.shape != shape for p in P):
        raise ValueError(f"probas: need arrays of one (n_rows, n_classes) shape, got {[p.shape for p in P]}")
    w = np.asarray(weights, dtype=np.float64)
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError(f"weights: must be finite and non-negative, got {w.tolist()}")
    keep = w > 0
    if not keep.any():
        return np.full(shape, 1.0 / shape[1])
    w = w[keep] / w[keep].sum()
    return sum(wk * p for wk, p in zip(w, (p for p, k in zip(P, keep) if k)))


def fused_predict(probas, weights, classes) -> np.ndarray:
    """Labels (from ``classes``) of the most probable fused class; ties go to the lowest index."""
    fused = fuse(probas, weights)
    classes = np.asarray(classes)
    if len(classes) != fused.shape[1]:
        raise ValueError(f"classes: {len(classes)} labels for {fused.shape[1]} probability columns")
    return classes[np.argmax(fused, axis=1)]


def accuracy(y_true, y_pred) -> float:
    """Fraction of rows with ``y_pred == y_true``."""
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    if y_true.shape != y_pred.shape or y_true.ndim != 1 or len(y_true) == 0:
        raise ValueError(f"y_true/y_pred: need equal non-empty 1-D arrays, got {y_true.shape} and {y_pred.shape}")
    return float(np.mean(y_true == y_pred))

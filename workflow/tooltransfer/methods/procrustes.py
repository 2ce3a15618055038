"""Orthogonal Procrustes on the shared objects (Schönemann 1966; Gower & Dijksterhuis 2004), as a
transfer method beyond the paper.

Each context's rows are centred on the mean of its shared objects' class means; the rotation
``R`` (orthogonal) and scale ``s`` that carry the source's class means of the shared objects
closest to the target's (least squares) map the source rows into the target's space. The
target rows stay as they are.
"""

from __future__ import annotations

import numpy as np

from .base import RowMethod


def class_means(X, y, classes) -> np.ndarray:
    """The mean row of each of ``classes`` (in order)."""
    return np.stack([np.asarray(X, dtype=np.float64)[np.asarray(y) == c].mean(axis=0) for c in classes])


def procrustes_map(Ms, Mt, scale: bool = True):
    """``(R, s)`` minimising ``|s Ms R - Mt|`` over orthogonal ``R`` (centred ``Ms``, ``Mt``)."""
    if Ms.shape != Mt.shape:
        raise ValueError(f"Procrustes needs one width in both contexts, got {Ms.shape[1]} and {Mt.shape[1]}")
    import scipy.linalg  # not imported at planning

    R, sv = scipy.linalg.orthogonal_procrustes(Ms, Mt)
    norm = float(np.sum(Ms * Ms))
    s = float(sv / norm) if scale and norm > 0 else 1.0
    return R, s


class Procrustes(RowMethod):
    name = "procrustes"
    label = "Procrustes"
    defaults = {"scale": True}

    def fit(self, Xs, ys, Xt, yt, *, rng, scale=True):
        shared = np.intersect1d(np.unique(ys), np.unique(yt))
        if shared.size < 2:
            raise ValueError(f"Procrustes needs two or more shared objects, got {shared.size}")
        Ms, Mt = class_means(Xs, ys, shared), class_means(Xt, yt, shared)
        cs, ct = Ms.mean(axis=0), Mt.mean(axis=0)
        R, s = procrustes_map(Ms - cs, Mt - ct, scale)
        return (lambda X: s * (np.asarray(X, dtype=np.float64) - cs) @ R + ct), (
            lambda X: np.asarray(X, dtype=np.float64)
        )

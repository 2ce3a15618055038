"""CORAL, correlation alignment (Sun, Feng & Saenko, "Return of frustratingly easy domain
adaptation", AAAI 2016), as a transfer method beyond the paper.

The source rows are whitened by their own covariance and re-coloured by the target's
(``C_s + eps I`` and ``C_t + eps I``, ``eps`` = the paper's 1), so that the transformed source
has the target's second-order statistics; both contexts are centred on their means and the
source moved to the target's. The target rows stay as they are. Labels are not used.
"""

from __future__ import annotations

import numpy as np

from .base import RowMethod


def _sqrtm_psd(C, power: float) -> np.ndarray:
    """``C ** power`` of a symmetric positive definite matrix (eigendecomposition)."""
    import scipy.linalg  # not imported at planning

    w, V = scipy.linalg.eigh(C)
    return (V * np.clip(w, np.finfo(float).tiny, None) ** power) @ V.T


def coral_map(Xs, Xt, eps: float = 1.0) -> np.ndarray:
    """The linear map ``A`` of CORAL: ``(C_s + eps I)^(-1/2) (C_t + eps I)^(1/2)``."""
    Xs, Xt = np.asarray(Xs, dtype=np.float64), np.asarray(Xt, dtype=np.float64)
    if Xs.shape[1] != Xt.shape[1]:
        raise ValueError(f"CORAL needs one width in both contexts, got {Xs.shape[1]} and {Xt.shape[1]}")
    d = Xs.shape[1]
    Cs = np.cov(Xs, rowvar=False).reshape(d, d) + eps * np.eye(d)
    Ct = np.cov(Xt, rowvar=False).reshape(d, d) + eps * np.eye(d)
    return _sqrtm_psd(Cs, -0.5) @ _sqrtm_psd(Ct, 0.5)


class CORAL(RowMethod):
    name = "coral"
    label = "CORAL"
    defaults = {"eps": 1.0}

    def fit(self, Xs, ys, Xt, yt, *, rng, eps=1.0):
        A = coral_map(Xs, Xt, eps)
        ms, mt = Xs.mean(axis=0), Xt.mean(axis=0)
        return (lambda X: (X - ms) @ A + mt), (lambda X: np.asarray(X, dtype=np.float64))

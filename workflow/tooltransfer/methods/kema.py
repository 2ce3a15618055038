"""Kernel Manifold Alignment (KEMA, Tuia & Camps-Valls 2016), the paper's baseline.

A float64 numpy/scipy port of the algorithm the authors ran (``docs/kema.md``),
quirks included. Rows are samples. The decisions the original leaves open:

* **Kernel width.** ``sigma_i = sigma_scale * mean distance`` of domain ``i``, computed on
  the rows that enter KEMA (after any small-domain duplication). ``sigma_mean="pairs"`` (the
  default, as the released code's ``15 * mean(pdist(X))``) averages over the distinct pairs
  ``i < j``; ``"matrix"`` over all ``n_i**2`` entries of the distance matrix, zero diagonal
  included (``mean(mean(L2_distance(X, X)))``, smaller by the factor ``(n_i - 1) / n_i``).
  Distances are computed directly from differences (exact zeros for identical rows), not by
  the ``|a|^2+|b|^2-2ab`` expansion.
* **kNN graph.** Column-wise stable sort of ``D_i``; ranks 2..k+1 get 1, ranks k+2.. get 0,
  rank 1 keeps its own distance (0 for the point itself; for duplicated rows the lower
  index sorts first); then ``max(G, G.T)``.
* **Symmetry and ranks.** ``KAK`` and ``KBK`` are formed blockwise (``K`` is block
  diagonal) and made exactly symmetric (diagonal blocks ``(P + P.T) / 2``, lower block = the
  upper one transposed; MATLAB's ``K*A*K`` differs from this by rounding only), so
  ``KBK`` *is* ``B = (KBK + KBK.T) / 2``. Both ranks are MATLAB's rule on an SVD
  (:func:`matlab_rank`), as MATLAB's ``rank`` computes them: the absolute eigenvalues of a
  symmetric matrix equal its singular values only up to rounding, and in real runs a value
  sits close enough to the tolerance for the two routes to count differently.
* **Reduced pencil.** ``V`` = eigenvectors of ``B`` whose ``|eigenvalue| > tol`` (the top
  ``r`` by magnitude, as ``eigs(B, r)``); ``eigh(Ar, Br)`` gives all ``r`` pairs. Of these the
  ``n_eig = min(rank KAK, rank KBK)`` of largest magnitude are kept (what MATLAB's deflation
  with ``eigs(..., 'LM')`` finds), sorted ascending, and the first
  ``nV = min(n_components, rank KBK, rank KAK)`` are used. Should ``Br`` not be positive
  definite (spurious negative eigenvalues of ``B`` beyond the tolerance), the pencil is solved
  by ``scipy.linalg.eig`` and real parts are taken.
* **Small domains.** A domain with fewer than ``min_rows`` rows (default 11 = k + 1) gets
  random rows of its own, drawn with replacement by ``rng``, appended until it has
  ``min_rows``; they enter everything, z-score statistics included (the authors duplicated
  before calling KEMA), and their output rows (the last ones) are dropped, so outputs keep
  the original row counts and order.
* **Sign alignment** (``align_signs=True``, off by default, not in the paper's code): for
  each latent dimension j, with ``m1_c`` / ``m2_c`` the means of ``Z1[:, j]`` / ``Z2[:, j]``
  over the (original) rows of class c, c over the classes present in both y1 and y2,
  ``s = sum_c (m1_c - mean(m1)) (m2_c - mean(m2))`` (the covariance of the class means;
  uncentred ``sum_c m1_c m2_c`` when only one class is shared); if ``s < 0`` the column j of
  ``Z2`` and ``Z2_test`` is negated. Domain 1 is never flipped.
* **Labels** are any integers; the sorted distinct ids of y1 and y2 become classes 1, 2, ...
  (all rows are labelled; the class graphs treat 0 as unlabelled, as in the original).
* **Execution.** ``rng=None`` means seed 0 (deterministic); BLAS runs single-threaded
  during the call by default (``blas_threads``), which is faster at these sizes.

The method (:class:`KEMA`, at the end): one kernel manifold alignment per repeat and modality;
conditions ``kema`` (faithful) and ``kema_aligned`` (latent signs aligned on the shared
objects), as ``kema.variants`` selects. scipy is imported inside the functions that use it:
the methods registry, which planning loads, imports this module.
"""

from __future__ import annotations

import contextlib
import time

import numpy as np

from ..threads import limited_blas_threads
from .base import Aligned, Method

__all__ = ["kema", "kema_timing", "matlab_rank", "sign_alignment", "class_mean_correlations", "KEMA"]

#: KEMA pads a domain of fewer rows to this many (:func:`kema`'s ``min_rows``, as the authors'
#: code does); the config check (:mod:`tooltransfer.validate`) reads it from here
KEMA_MIN_ROWS = 11


# ----------------------------------------------------------------------------- ranks
def matlab_tolerance(singular_values, shape) -> float:
    """MATLAB's ``rank`` tolerance: ``max(shape) * eps(max singular value)``."""
    s = np.abs(np.asarray(singular_values, dtype=np.float64))
    smax = float(s.max()) if s.size else 0.0
    return max(shape) * float(np.spacing(smax))


def _rank_from_singular_values(singular_values, shape) -> int:
    s = np.abs(np.asarray(singular_values, dtype=np.float64))
    if s.size == 0:
        return 0
    return int(np.count_nonzero(s > matlab_tolerance(s, shape)))


def matlab_rank(M) -> int:
    """Numerical rank by MATLAB's rule: singular values (SVD) above ``max(shape) * eps(s_max)``."""
    M = np.asarray(M, dtype=np.float64)
    if M.ndim != 2:
        raise ValueError(f"M: expected a 2-D matrix, got shape {M.shape}")
    if M.size == 0:
        return 0
    import scipy.linalg  # not imported at planning (the methods registry loads this module)

    s = scipy.linalg.svd(M, compute_uv=False, check_finite=False)
    return _rank_from_singular_values(s, M.shape)


# ----------------------------------------------------------------------------- graphs
def _distances(X):
    """Euclidean and squared Euclidean distance matrices of the rows of X."""
    from scipy.spatial.distance import pdist, squareform  # not imported at planning

    sq = squareform(pdist(X, "sqeuclidean"))
    return np.sqrt(sq), sq


SIGMA_MEANS = ("pairs", "matrix")


def rbf_sigma(D, sigma_scale: float = 15.0, sigma_mean: str = "pairs") -> float:
    """``sigma_scale`` times the mean distance of the square distance matrix D.

    ``"pairs"``: over the distinct pairs (the strict upper triangle, as ``pdist``);
    ``"matrix"``: over all n**2 entries, zero diagonal included.
    """
    if sigma_mean == "matrix":
        return float(sigma_scale * D.mean())
    n = D.shape[0]
    if n < 2:
        return 0.0
    return float(sigma_scale * D[np.triu_indices(n, 1)].mean())


def rbf_kernel(sqdist, sigma: float):
    """``exp(-sqdist / (2 sigma**2))``."""
    return np.exp(-sqdist / (2.0 * sigma * sigma))


def knn_graph(D, k: int = 10):
    """kNN graph of a symmetric distance matrix by the original's column-sort rule (docs/kema.md,
    step 2), then max(G, G.T).

    For each column j (stable sort of D[:, j]): ranks 2..k+1 get 1, ranks k+2.. get 0, rank 1
    keeps its own distance.
    """
    n = D.shape[0]
    if n <= k:
        raise ValueError(f"D: the kNN graph needs more than k={k} rows, got {n}")
    # D is symmetric, so column j is row j: work on rows (contiguous). The k+1 first of a
    # stable sort are the entries below the (k+1)-th smallest value plus, among the entries
    # equal to it, the first ones by index; rank 1 is the first index of the minimum.
    kth = np.partition(D, k, axis=1)[:, k : k + 1]
    tie = kth == D
    need = (k + 1) - np.count_nonzero(kth > D, axis=1)[:, None]
    G = ((kth > D) | (tie & (np.cumsum(tie, axis=1) <= need))).astype(np.float64)
    rows = np.arange(n)
    first = np.argmin(D, axis=1)
    G[rows, first] = D[rows, first]
    return np.maximum(G, G.T)  # G here is the transpose of the column-wise graph


def laplacian(W):
    """``diag(rowsum(W)) - W``."""
    L = -W
    L[np.diag_indices_from(L)] += W.sum(axis=1)
    return L


def class_graphs(Y, total: float):
    """Same-class and different-class graphs of 1-based labels Y (0 = unlabelled).

    Diagonal included; rows and columns of unlabelled points are zero; each graph is rescaled
    so that its sum equals ``total``.
    """
    Y = np.asarray(Y)
    labelled = Y > 0
    both = labelled[:, None] & labelled[None, :]
    same = Y[:, None] == Y[None, :]
    Ws = (same & both).astype(np.float64)
    Wd = (~same & both).astype(np.float64)
    ss, sd = Ws.sum(), Wd.sum()
    if ss == 0:
        raise ValueError("y1, y2: no labelled sample")
    if sd == 0:
        raise ValueError("y1, y2: at least two distinct classes are needed")
    Ws *= total / ss
    Wd *= total / sd
    return Ws, Wd


def _sandwich(K1, K2, M):
    """``blockdiag(K1, K2) @ M @ blockdiag(K1, K2)`` for symmetric M, exactly symmetric.

    Computed blockwise; the diagonal blocks are symmetrised, ``(P + P.T) / 2``, and the lower
    off-diagonal block is the transpose of the upper one (their difference is rounding only).
    """
    n1 = K1.shape[0]
    out = np.empty_like(M)
    P11 = K1 @ M[:n1, :n1] @ K1
    P22 = K2 @ M[n1:, n1:] @ K2
    out[:n1, :n1] = (P11 + P11.T) / 2.0
    out[n1:, n1:] = (P22 + P22.T) / 2.0
    out[:n1, n1:] = K1 @ M[:n1, n1:] @ K2
    out[n1:, :n1] = out[:n1, n1:].T
    return out


# ----------------------------------------------------------------------------- z-score
def zscore_stats(P):
    """Column mean and sample std (ddof=1) of P; a zero std becomes 1."""
    mean = P.mean(axis=0)
    std = P.std(axis=0, ddof=1) if P.shape[0] > 1 else np.zeros(P.shape[1])
    std = np.where(std == 0, 1.0, std)
    return mean, std


def _zscore(P, mean, std):
    return (P - mean) / std


# ----------------------------------------------------------------------------- inputs
def _as_rng(rng):
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(rng)


def _check_X(name, X, d=None):
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D array (rows are samples), got shape {X.shape}")
    if d is not None and X.shape[1] != d:
        raise ValueError(f"{name}: expected {d} columns like X1, got {X.shape[1]}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name}: contains NaN or infinite values")
    return X


def _check_y(name, y, n):
    y = np.asarray(y)
    if y.ndim != 1 or y.shape[0] != n:
        raise ValueError(f"{name}: expected {n} labels (one per row), got shape {y.shape}")
    if y.dtype.kind not in "iu":
        if y.dtype.kind == "f" and np.all(np.isfinite(y)) and np.all(y == np.round(y)):
            y = y.astype(np.int64)
        else:
            raise ValueError(f"{name}: labels must be integers, got dtype {y.dtype}")
    return y


def _pad(X, y, min_rows, rng):
    """Append random rows of (X, y) until there are ``min_rows``; returns the new indices."""
    n = X.shape[0]
    if n >= min_rows:
        return X, y, np.empty(0, dtype=np.int64)
    extra = rng.integers(0, n, size=min_rows - n)
    return np.vstack([X, X[extra]]), np.concatenate([y, y[extra]]), extra


# ----------------------------------------------------------------------------- KEMA
def _solve_pencil(KAK, B, rank_kak, rank_b):
    """Reduced generalized eigenproblem ``KAK u = lambda B u`` (docs/kema.md, steps 5-6).

    ``V`` is the ``rank_b`` eigenvectors of ``B`` of largest magnitude. Returns the kept
    eigenvalues (ascending, ``min(rank_kak, rank_b)`` of largest magnitude), their
    eigenvectors U in the full space (columns, ``u' Br u = 1``) and whether the non-symmetric
    fallback solver was needed.
    """
    import scipy.linalg  # not imported at planning (the methods registry loads this module)

    w, V = scipy.linalg.eigh(B, driver="evd", check_finite=False)
    V = V[:, np.argsort(-np.abs(w), kind="stable")[:rank_b]]
    Ar = V.T @ KAK @ V
    Br = V.T @ B @ V
    Ar = (Ar + Ar.T) / 2.0
    Br = (Br + Br.T) / 2.0
    fallback = False
    try:
        lam, u = scipy.linalg.eigh(Ar, Br, check_finite=False)
    except np.linalg.LinAlgError:
        fallback = True
        lam, u = scipy.linalg.eig(Ar, Br, check_finite=False)
        u = u / np.sqrt(np.einsum("ij,ij->j", u.conj(), Br @ u).astype(complex))
    else:
        u = u / np.sqrt(np.einsum("ij,ij->j", u, Br @ u))
    n_eig = min(rank_kak, rank_b)
    keep = np.argsort(-np.abs(lam), kind="stable")[:n_eig]
    keep = keep[np.argsort(lam[keep].real, kind="stable")]
    return lam[keep], V @ u[:, keep], fallback


def kema(
    X1,
    y1,
    X2,
    y2,
    X2_test,
    *,
    sigma_scale: float = 15.0,
    k: int = 10,
    mu: float = 0.5,
    n_components: int = 100,
    align_signs: bool = False,
    sigma_mean: str = "pairs",
    min_rows: int = KEMA_MIN_ROWS,
    rng=None,
    return_info: bool = False,
    blas_threads: int | None = 1,
):
    """Align source (X1, y1) and target (X2, y2) by KEMA; project X2_test like X2.

    Labels are any integers (object ids; the same id is the same class in both domains).
    ``sigma_mean`` is how the kernel width averages distances ("pairs" | "matrix", above).
    Returns ``(Z1, Z2, Z2_test)``: z-scored latent features with ``nV <= n_components``
    columns and the input row counts. With ``return_info=True`` a fourth item, a dict:
    ``eigenvalues`` (the nV kept, ascending), ``sigmas``, ``ranks`` (KAK, KBK, B), ``n_eig``,
    ``n_components`` (nV), ``classes`` (label of class 1, 2, ...), ``pad_index`` (rows
    duplicated per domain), ``projections`` (P1, P2, Pt before z-scoring, padded rows
    included), ``zscore`` ((mean1, std1), (mean2, std2)), ``signs`` (applied to domain 2),
    ``general_solver``, ``pencil`` (the ``KAK`` and ``B`` whose ranks were counted).
    ``rng`` (Generator or seed; None = seed 0) draws the rows duplicated in a domain with
    fewer than ``min_rows`` rows. ``blas_threads`` limits the BLAS thread pool during the call
    (None: leave it); at these sizes threading costs more than it gains.
    """
    X1 = _check_X("X1", X1)
    d = X1.shape[1]
    X2 = _check_X("X2", X2, d)
    Xt = _check_X("X2_test", X2_test, d)
    y1 = _check_y("y1", y1, X1.shape[0])
    y2 = _check_y("y2", y2, X2.shape[0])
    if int(k) != k or k < 1:
        raise ValueError(f"k: expected a positive integer, got {k!r}")
    k = int(k)
    if min_rows < k + 1:
        raise ValueError(f"min_rows: must exceed k={k} (the kNN graph needs k+1 rows), got {min_rows}")
    if not 0.0 <= mu <= 1.0:
        raise ValueError(f"mu: expected a value in [0, 1], got {mu!r}")
    if int(n_components) != n_components or n_components < 1:
        raise ValueError(f"n_components: expected a positive integer, got {n_components!r}")
    if not sigma_scale > 0:
        raise ValueError(f"sigma_scale: expected a positive number, got {sigma_scale!r}")
    if sigma_mean not in SIGMA_MEANS:
        raise ValueError(f"sigma_mean: expected one of {', '.join(SIGMA_MEANS)}, got {sigma_mean!r}")
    if X1.shape[0] == 0 or X2.shape[0] == 0:
        raise ValueError("X1, X2: each domain needs at least one row")

    # labels -> 1-based classes shared by both domains
    classes, Y = np.unique(np.concatenate([y1, y2]), return_inverse=True)
    Y = Y.astype(np.int64) + 1
    c1, c2 = Y[: X1.shape[0]], Y[X1.shape[0] :]

    gen = _as_rng(0 if rng is None else rng)
    limit = contextlib.nullcontext() if blas_threads is None else limited_blas_threads(blas_threads)
    with limit:
        return _kema(
            X1,
            c1,
            X2,
            c2,
            Xt,
            classes,
            sigma_scale,
            k,
            mu,
            int(n_components),
            align_signs,
            sigma_mean,
            min_rows,
            gen,
            return_info,
        )


def _kema(
    X1,
    c1,
    X2,
    c2,
    Xt,
    classes,
    sigma_scale,
    k,
    mu,
    n_components,
    align_signs,
    sigma_mean,
    min_rows,
    gen,
    return_info,
):
    import scipy.linalg  # not imported at planning (the methods registry loads this module)
    from scipy.spatial.distance import cdist

    m1, m2 = X1.shape[0], X2.shape[0]
    X1p, c1p, pad1 = _pad(X1, c1, min_rows, gen)
    X2p, c2p, pad2 = _pad(X2, c2, min_rows, gen)
    n1 = X1p.shape[0]

    # 1. kernels
    D1, S1 = _distances(X1p)
    D2, S2 = _distances(X2p)
    sigma1, sigma2 = rbf_sigma(D1, sigma_scale, sigma_mean), rbf_sigma(D2, sigma_scale, sigma_mean)
    if sigma1 == 0 or sigma2 == 0:
        raise ValueError("X1, X2: all rows of a domain are identical (zero kernel width)")
    K1, K2 = rbf_kernel(S1, sigma1), rbf_kernel(S2, sigma2)
    KT = rbf_kernel(cdist(X2p, Xt, "sqeuclidean"), sigma2)

    # 2.-4. graphs, Laplacians, pencil
    W = scipy.linalg.block_diag(knn_graph(D1, k), knn_graph(D2, k))
    Ws, Wd = class_graphs(np.concatenate([c1p, c2p]), W.sum())
    A = (1.0 - mu) * laplacian(W) + mu * laplacian(Ws)
    Bm = laplacian(Wd)
    KAK = _sandwich(K1, K2, A)
    B = _sandwich(K1, K2, Bm)  # = (KBK + KBK.T) / 2

    # 5.-6. reduced generalized eigenproblem
    rank_kak, rank_b = matlab_rank(KAK), matlab_rank(B)
    lam, U, fallback = _solve_pencil(KAK, B, rank_kak, rank_b)
    rank_kbk = rank_b  # KBK is formed symmetric, so it is B
    nV = min(n_components, rank_kbk, rank_kak, lam.shape[0])
    if nV == 0:
        raise ValueError("X1, X2: the KEMA pencil has rank 0 (no latent dimension)")
    lam, U = lam[:nV], U[:, :nV]

    # 7. projections, z-scores
    E1, E2 = U[:n1], U[n1:]
    P1, P2, Pt = K1 @ E1, K2 @ E2, KT.T @ E2
    P1, P2, Pt = np.real(P1), np.real(P2), np.real(Pt)
    mean1, std1 = zscore_stats(P1)
    mean2, std2 = zscore_stats(P2)
    Z1 = _zscore(P1, mean1, std1)[:m1]
    Z2 = _zscore(P2, mean2, std2)[:m2]
    Zt = _zscore(Pt, mean2, std2)

    # 8. optional sign alignment of domain 2
    signs = np.ones(nV)
    if align_signs:
        signs = sign_alignment(Z1, c1, Z2, c2)
        Z2, Zt = Z2 * signs, Zt * signs
    if not return_info:
        return Z1, Z2, Zt
    info = {
        "eigenvalues": np.real(lam),
        "n_components": nV,
        "sigmas": (sigma1, sigma2),
        "ranks": {"KAK": rank_kak, "KBK": rank_kbk, "B": rank_b},
        "n_eig": min(rank_kak, rank_kbk),
        "general_solver": fallback,
        "classes": classes,
        "pad_index": (pad1, pad2),
        "projections": (P1, P2, Pt),
        "zscore": ((mean1, std1), (mean2, std2)),
        "signs": signs,
        "pencil": {"KAK": KAK, "B": B},
    }
    return Z1, Z2, Zt, info


def _shared_class_means(Z1, c1, Z2, c2):
    """Per-class means of Z1 and Z2 (rows: the classes present in both, ascending)."""
    shared = np.intersect1d(c1, c2)
    m1 = np.stack([Z1[c1 == c].mean(axis=0) for c in shared]) if shared.size else np.zeros((0, Z1.shape[1]))
    m2 = np.stack([Z2[c2 == c].mean(axis=0) for c in shared]) if shared.size else np.zeros((0, Z2.shape[1]))
    return m1, m2


def sign_alignment(Z1, c1, Z2, c2):
    """Per-column signs (+1/-1) for Z2 making shared-class means co-vary with Z1's."""
    m1, m2 = _shared_class_means(Z1, c1, Z2, c2)
    if m1.shape[0] == 0:
        return np.ones(Z1.shape[1])
    if m1.shape[0] > 1:
        m1, m2 = m1 - m1.mean(axis=0), m2 - m2.mean(axis=0)
    s = np.einsum("cj,cj->j", m1, m2)
    return np.where(s < 0, -1.0, 1.0)


def class_mean_correlations(Z1, y1, Z2, y2):
    """Per latent dimension, the Pearson correlation between the domains' class means.

    Over the classes present in both y1 and y2: ``corr(mean of Z1[:, j] per class, mean of
    Z2[:, j] per class)``; NaN where fewer than 2 classes are shared or a column is constant.
    A negative value means the dimension orders the shared classes oppositely in the two
    domains (anti-aligned).
    """
    m1, m2 = _shared_class_means(np.asarray(Z1), np.asarray(y1), np.asarray(Z2), np.asarray(y2))
    out = np.full(m1.shape[1], np.nan)
    if m1.shape[0] < 2:
        return out
    a, b = m1 - m1.mean(axis=0), m2 - m2.mean(axis=0)
    norm = np.sqrt((a * a).sum(axis=0) * (b * b).sum(axis=0))
    ok = norm > 0
    out[ok] = (a * b).sum(axis=0)[ok] / norm[ok]
    return out


def kema_timing(n1=300, n2=200, d=100, repeats=5, seed=0, n_test=50, blas_threads=1) -> dict:
    """Median wall time (seconds) of one :func:`kema` call on random class-structured data.

    15 classes in domain 1, 10 of them in domain 2; ``blas_threads`` is passed to kema.
    """
    rng = np.random.default_rng(seed)
    n_classes = 15
    means = rng.normal(0.0, 1.0, (n_classes, d))
    y1 = np.arange(n1) % n_classes
    shared = np.arange(max(1, (2 * n_classes) // 3))
    y2 = shared[np.arange(n2) % shared.size]
    X1 = means[y1] + rng.normal(0.0, 1.0, (n1, d))
    X2 = 2.0 * means[y2] + rng.normal(0.0, 1.0, (n2, d))
    Xt = 2.0 * means[rng.integers(0, n_classes, n_test)] + rng.normal(0.0, 1.0, (n_test, d))
    times = []
    for _ in range(int(repeats)):
        t0 = time.perf_counter()
        kema(X1, y1, X2, y2, Xt, blas_threads=blas_threads)
        times.append(time.perf_counter() - t0)
    threads = blas_threads
    if threads is None:
        try:
            from threadpoolctl import threadpool_info

            threads = max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
        except (ImportError, ValueError):  # pragma: no cover
            threads = None
    return {
        "n1": n1,
        "n2": n2,
        "d": d,
        "n_test": n_test,
        "repeats": int(repeats),
        "blas_threads": threads,
        "times_s": times,
        "median_s": float(np.median(times)),
    }


# ----------------------------------------------------------------------------- the method
#: variant -> condition
VARIANTS = {"faithful": "kema", "aligned": "kema_aligned"}


class KEMA(Method):
    """KEMA, the paper's baseline (:func:`kema`), with its faithful and sign-aligned conditions."""

    name = "kema"
    label = "KEMA"
    section = "kema"
    section_skip = ("variants",)  # which conditions the classifiers test: not the alignment's
    section_classify = ("variants",)

    def check_config(self, config):
        k = config["kema"]["k"]
        if k >= KEMA_MIN_ROWS:
            raise ValueError(
                f"kema.k = {k} must be at most {KEMA_MIN_ROWS - 1}: a domain smaller than {KEMA_MIN_ROWS} rows "
                f"is padded to {KEMA_MIN_ROWS}, as the authors' code does, and the kNN graph needs k + 1 rows"
            )

    def conditions(self, params):
        return tuple(VARIANTS[v] for v in VARIANTS if v in params.kema_variants)

    def align(self, problems, *, params, options, context, log):
        log(f"{context['name']}: {len(problems)} KEMA alignments")
        out = {}
        for p in problems:
            a, b, novel_t = p.align_source, p.align_target, p.target_novel
            Z1, Z2, Z2t = kema(
                a.X, a.y, b.X, b.y, novel_t.X, rng=p.seed, sigma_mean=params.kema_sigma_mean, **params.kema
            )
            test = Z2t[p.test_mask]
            signs = sign_alignment(Z1, a.y, Z2, b.y)
            out[p.key] = Aligned(train=Z1[p.source_novel], test={"kema": test, "kema_aligned": test * signs})
        return out, None

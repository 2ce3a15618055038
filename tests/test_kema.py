"""KEMA (tooltransfer.methods.kema) against known structure and a step-by-step reference."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.stats import ortho_group

from tooltransfer.methods import kema as km
from tooltransfer.methods.kema import kema, kema_timing, matlab_rank

EPS = np.finfo(np.float64).eps


# ----------------------------------------------------------------------------- helpers
def rotated_domains(seed, n_classes=15, n_shared=12, d=3, per=12, sep=10.0, c=3.0, noise=0.01):
    """Domain 2 = c * (domain 1's rows) @ Q + noise; novel classes only in the target test set.

    Returns X1, y1, X2, y2, X2_test, y_test and the mask of X1's shared-class rows; X2_test
    holds the images of X1's novel-class rows, in the same order.
    """
    rng = np.random.default_rng(seed)
    means = rng.normal(0.0, sep, (n_classes, d))
    cls = np.repeat(np.arange(n_classes), per)
    y1 = 7 * cls - 20  # arbitrary integer ids, negative ones included
    X1 = means[cls] + rng.normal(0.0, 1.0, (cls.size, d))
    Q = ortho_group.rvs(d, random_state=rng)
    shared = np.isin(cls, np.arange(n_shared))
    X2 = c * X1[shared] @ Q + noise * rng.normal(size=(shared.sum(), d))
    Xt = c * X1[~shared] @ Q + noise * rng.normal(size=((~shared).sum(), d))
    return X1, y1, X2, y1[shared], Xt, y1[~shared], shared


def nearest_mean(Ztr, ytr, Zte):
    classes = np.unique(ytr)
    M = np.stack([Ztr[ytr == c].mean(axis=0) for c in classes])
    return classes[np.argmin(((Zte[:, None] - M[None]) ** 2).sum(-1), axis=1)]


def one_nn(Ztr, ytr, Zte):
    return ytr[np.argmin(((Zte[:, None] - Ztr[None]) ** 2).sum(-1), axis=1)]


def loo_one_nn(Z, y):
    D = ((Z[:, None] - Z[None]) ** 2).sum(-1)
    np.fill_diagonal(D, np.inf)
    return np.mean(y[np.argmin(D, axis=1)] == y)


def small_problem(seed=0, n1=30, n2=20, d=4, n_classes=5, shift=3.0):
    rng = np.random.default_rng(seed)
    means = rng.normal(0.0, shift, (n_classes, d))
    y1 = np.arange(n1) % n_classes
    y2 = np.arange(n2) % (n_classes - 1)
    X1 = means[y1] + rng.normal(size=(n1, d))
    X2 = 2.0 * means[y2] @ ortho_group.rvs(d, random_state=rng) + rng.normal(size=(n2, d))
    Xt = rng.normal(size=(7, d)) * 3.0
    return X1, y1, X2, y2, Xt


# ----------------------------------------------------------------------------- transfer
def test_rotated_domains_transfer_novel_classes_with_sign_alignment(capsys):
    acc = {False: [], True: []}
    for seed in range(6):
        X1, y1, X2, y2, Xt, yt, shared = rotated_domains(seed)
        for align in (False, True):
            Z1, Z2, Zt = kema(X1, y1, X2, y2, Xt, align_signs=align)
            novel = ~shared
            acc[align].append(
                (
                    np.mean(one_nn(Z1[novel], y1[novel], Zt) == yt),
                    np.mean(nearest_mean(Z1[novel], y1[novel], Zt) == yt),
                )
            )
            if align:
                # shared classes line up across domains
                assert np.mean(nearest_mean(Z1[shared], y1[shared], Z2) == y2) > 0.9
    faithful, aligned = np.mean(acc[False], axis=0), np.mean(acc[True], axis=0)
    with capsys.disabled():
        print(f"\nnovel-class transfer (1-NN, nearest mean): faithful {faithful}, aligned {aligned}")
    assert np.all(aligned > 0.8)
    # the faithful variant (no sign alignment, docs/kema.md, step 8) transfers much worse here
    assert np.all(faithful < aligned - 0.2)


def test_rotated_domains_class_structure_preserved():
    X1, y1, X2, y2, Xt, yt, shared = rotated_domains(2)
    Z1, Z2, Zt = kema(X1, y1, X2, y2, Xt, align_signs=True)
    assert loo_one_nn(Zt, yt) > 0.95
    assert loo_one_nn(Z1, y1) > 0.95
    assert loo_one_nn(Z2, y2) > 0.95
    # X2_test rows are images of X1's novel rows: the leading latent dimension matches row by row
    assert np.corrcoef(Z1[~shared][:, 0], Zt[:, 0])[0, 1] > 0.95


def test_sign_alignment_rule():
    c1 = np.array([1, 1, 2, 2, 3, 3])
    c2 = np.array([1, 2, 2, 3])
    Z1 = np.array([[1.0, 5.0], [1.0, 5.0], [2.0, 0.0], [2.0, 0.0], [3.0, 1.0], [3.0, 1.0]])
    # column 0 co-varies with Z1's class means, column 1 against them
    Z2 = np.array([[10.0, -5.0], [20.0, 0.0], [20.0, 0.0], [30.0, 9.0]])
    np.testing.assert_array_equal(km.sign_alignment(Z1, c1, Z2, c2), [1.0, -1.0])
    # one shared class: the sign of the uncentred product of class means
    np.testing.assert_array_equal(
        km.sign_alignment(Z1[:2], c1[:2], np.array([[-1.0, 2.0]]), np.array([1])), [-1.0, 1.0]
    )


def test_align_signs_only_flips_domain2_columns():
    X1, y1, X2, y2, Xt = small_problem(3)
    Z1, Z2, Zt, info = kema(X1, y1, X2, y2, Xt, return_info=True)
    A1, A2, At, ainfo = kema(X1, y1, X2, y2, Xt, align_signs=True, return_info=True)
    s = ainfo["signs"]
    assert set(np.unique(s)) <= {-1.0, 1.0}
    np.testing.assert_array_equal(info["signs"], np.ones_like(s))
    np.testing.assert_array_equal(A1, Z1)
    np.testing.assert_array_equal(A2, Z2 * s)
    np.testing.assert_array_equal(At, Zt * s)
    # the protocol's aligned variant: the faithful outputs times these signs, from the same call
    np.testing.assert_array_equal(km.sign_alignment(Z1, y1, Z2, y2), s)


# ----------------------------------------------------------------------------- ranks
def test_matlab_rank_known_rank():
    rng = np.random.default_rng(0)
    U = ortho_group.rvs(40, random_state=rng)
    V = ortho_group.rvs(30, random_state=rng)
    s = np.r_[np.linspace(5.0, 1.0, 7), np.full(23, 1e-20)]
    A = U[:, :30] @ np.diag(s) @ V.T
    assert matlab_rank(A) == 7
    assert matlab_rank(A.T) == 7
    assert matlab_rank(np.zeros((3, 4))) == 0


def test_matlab_rank_tolerance_differs_from_numpy():
    # tol_matlab = n * spacing(s_max) = n * eps for s_max in [1, 2); numpy's: s_max * n * eps
    n = 50
    s = np.r_[1.99, np.ones(5), 1.5 * n * EPS, np.zeros(n - 7)]
    A = np.diag(s)[np.random.default_rng(1).permutation(n)]  # exact singular values
    assert matlab_rank(A) == 7
    assert np.linalg.matrix_rank(A) == 6
    # the same with a dense rotation (singular values move by ~eps, far from both tolerances)
    rng = np.random.default_rng(2)
    U, V = ortho_group.rvs(n, random_state=rng), ortho_group.rvs(n, random_state=rng)
    M = U @ np.diag(s) @ V.T
    assert matlab_rank(M) == 7
    assert np.linalg.matrix_rank(M) == 6
    assert km.matlab_tolerance(s, A.shape) == n * np.spacing(1.99) == n * EPS


def kema_matrices(X1, y1, X2, y2, sigma_scale=15.0):
    """KEMA's KAK and B as formed, and MATLAB's literal ``K*A*K`` / ``K*B*K``."""
    D1, S1 = km._distances(X1)
    D2, S2 = km._distances(X2)
    K1 = km.rbf_kernel(S1, km.rbf_sigma(D1, sigma_scale))
    K2 = km.rbf_kernel(S2, km.rbf_sigma(D2, sigma_scale))
    W = scipy.linalg.block_diag(km.knn_graph(D1), km.knn_graph(D2))
    _, Y = np.unique(np.r_[y1, y2], return_inverse=True)
    Ws, Wd = km.class_graphs(Y + 1, W.sum())
    A = 0.5 * km.laplacian(W) + 0.5 * km.laplacian(Ws)
    Bm = km.laplacian(Wd)
    Kb = scipy.linalg.block_diag(K1, K2)
    return km._sandwich(K1, K2, A), km._sandwich(K1, K2, Bm), Kb @ A @ Kb, Kb @ Bm @ Kb


def decades_from_tolerance(M):
    """How far (in decades) the singular value nearest MATLAB's tolerance sits from it."""
    s = scipy.linalg.svdvals(M)
    s = s[s > 0]
    return float(np.min(np.abs(np.log10(s / km.matlab_tolerance(s, M.shape)))))


def test_kema_matrices_symmetric_and_ranks_match_literal_svd():
    # a narrow kernel: every singular value sits over a decade from MATLAB's tolerance, so
    # KEMA's blockwise-symmetric matrices and MATLAB's literal products must have one rank
    X1, y1, X2, y2, Xt = small_problem(5)
    KAK, B, KAK_lit, KBK_lit = kema_matrices(X1, y1, X2, y2, sigma_scale=0.5)
    assert np.array_equal(KAK, KAK.T) and np.array_equal(B, B.T)
    np.testing.assert_allclose(KAK, KAK_lit, rtol=0, atol=1e-12 * np.abs(KAK_lit).max())
    np.testing.assert_allclose(B, (KBK_lit + KBK_lit.T) / 2, rtol=0, atol=1e-12 * np.abs(B).max())
    assert min(decades_from_tolerance(M) for M in (KAK, B, KAK_lit, KBK_lit)) > 1.0
    _, _, _, info = kema(X1, y1, X2, y2, Xt, sigma_scale=0.5, return_info=True)
    assert info["ranks"]["KAK"] == matlab_rank(KAK) == matlab_rank(KAK_lit)
    assert info["ranks"]["KBK"] == info["ranks"]["B"] == matlab_rank(B) == matlab_rank(KBK_lit)


def test_ranks_follow_matlabs_svd_rule_where_a_value_sits_at_the_tolerance():
    # the paper's kernel on this problem puts a singular value of KAK within 0.001 decade of
    # the tolerance: counted from eigenvalue magnitudes, the rank depends on the CPU and the
    # LAPACK kernels (17 on some AMD EPYC CPUs under OpenBLAS's Haswell/Zen kernels, 16 by the
    # SVD); KEMA counts by the SVD, as MATLAB's rank does
    X1, y1, X2, y2, Xt = small_problem(5)
    KAK, B, _, _ = kema_matrices(X1, y1, X2, y2)
    assert decades_from_tolerance(KAK) < 0.01
    _, _, _, info = kema(X1, y1, X2, y2, Xt, return_info=True)
    assert info["ranks"]["KAK"] == matlab_rank(KAK)
    assert info["ranks"]["KBK"] == info["ranks"]["B"] == matlab_rank(B)
    assert info["n_eig"] == min(matlab_rank(KAK), matlab_rank(B))


def test_pencil_keeps_the_largest_magnitude_pairs_then_sorts_ascending():
    rng = np.random.default_rng(6)
    n = 12
    Q = ortho_group.rvs(n, random_state=rng)
    B = Q @ np.diag(np.r_[np.linspace(1.0, 2.0, 8), np.zeros(4)]) @ Q.T
    B = (B + B.T) / 2
    KAK = rng.normal(size=(n, n))
    KAK = KAK @ KAK.T
    lam_all, _, fallback = km._solve_pencil(KAK, B, rank_kak=n, rank_b=km.matlab_rank(B))
    assert km.matlab_rank(B) == 8 and not fallback and lam_all.size == 8
    assert np.all(np.diff(lam_all) >= 0)
    lam5, U5, _ = km._solve_pencil(KAK, B, rank_kak=5, rank_b=8)
    np.testing.assert_allclose(lam5, lam_all[-5:], rtol=1e-10)  # as eigs(..., 'LM') deflation
    # generalized eigenpairs of the reduced pencil, normalised to u' B u = 1
    np.testing.assert_allclose(U5.T @ B @ U5, np.eye(5), atol=1e-9)
    V = U5  # in range(B): residual of KAK U = B U diag(lam) projected onto range(B)
    w, E = scipy.linalg.eigh(B)
    P = E[:, w > 1e-8]
    np.testing.assert_allclose(P.T @ (KAK @ V - B @ V * lam5), 0, atol=1e-8 * np.abs(KAK).max())


def test_pencil_falls_back_to_general_solver_when_reduced_b_is_indefinite():
    rng = np.random.default_rng(7)
    n = 8
    Q = ortho_group.rvs(n, random_state=rng)
    B = Q @ np.diag([2.0, 1.0, -0.5, 0, 0, 0, 0, 0]) @ Q.T
    B = (B + B.T) / 2
    KAK = rng.normal(size=(n, n))
    KAK = KAK @ KAK.T
    lam, U, fallback = km._solve_pencil(KAK, B, rank_kak=n, rank_b=km.matlab_rank(B))
    assert fallback and km.matlab_rank(B) == 3 and lam.size == 3
    assert np.all(np.diff(lam.real) >= 0)
    w, E = scipy.linalg.eigh(B)
    P = E[:, np.abs(w) > 1e-8]
    np.testing.assert_allclose(P.T @ (KAK @ U - B @ U * lam), 0, atol=1e-8 * np.abs(KAK).max())


# ----------------------------------------------------------------------------- graphs
def literal_knn_graph(D, k):
    n = D.shape[0]
    G = D.copy()
    for j in range(n):
        order = np.argsort(D[:, j], kind="stable")
        G[order[1 : k + 1], j] = 1.0
        G[order[k + 1 :], j] = 0.0
    return np.maximum(G, G.T)


def test_knn_graph_matches_column_sort_rule_with_ties_and_duplicates():
    # integer grid points: many equal distances; plus duplicated rows (distance exactly 0)
    g = np.array([(i, j) for i in range(5) for j in range(4)], dtype=float)
    X = np.vstack([g, g[[3, 7, 7]]])
    D, _ = km._distances(X)
    for k in (1, 3, 10):
        np.testing.assert_array_equal(km.knn_graph(D, k), literal_knn_graph(D, k))
    G = km.knn_graph(D, 10)
    assert np.array_equal(G, G.T)
    assert set(np.unique(G)) <= {0.0, 1.0}
    # the first sorted entry keeps its own distance: 0 on the diagonal without duplicates
    rng = np.random.default_rng(0)
    D2, _ = km._distances(rng.normal(size=(30, 3)))
    G2 = km.knn_graph(D2, 10)
    np.testing.assert_array_equal(G2, literal_knn_graph(D2, 10))
    assert np.all(np.diag(G2) == 0) and np.all(G2.sum(axis=0) >= 10)
    with pytest.raises(ValueError, match="more than k"):
        km.knn_graph(D2[:10, :10], 10)


def test_class_graphs_and_laplacian():
    Y = np.array([1, 2, 1, 0, 2, 3])
    Ws, Wd = km.class_graphs(Y, total=42.0)
    assert Ws.sum() == pytest.approx(42.0) and Wd.sum() == pytest.approx(42.0)
    assert np.all(Ws[3] == 0) and np.all(Ws[:, 3] == 0) and np.all(Wd[3] == 0)
    same = (Y[:, None] == Y[None, :]) & (Y[:, None] > 0) & (Y[None, :] > 0)
    diff = (Y[:, None] != Y[None, :]) & (Y[:, None] > 0) & (Y[None, :] > 0)
    np.testing.assert_allclose(Ws, same * 42.0 / same.sum())
    np.testing.assert_allclose(Wd, diff * 42.0 / diff.sum())
    assert Ws[0, 0] > 0  # diagonal included
    L = km.laplacian(Ws)
    np.testing.assert_allclose(L, np.diag(Ws.sum(1)) - Ws)
    np.testing.assert_allclose(L.sum(axis=1), 0, atol=1e-12)
    with pytest.raises(ValueError, match="two distinct classes"):
        km.class_graphs(np.array([4, 4, 4]), 1.0)


def test_sigma_is_the_mean_over_distinct_pairs_or_over_the_whole_matrix():
    X = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 8.0]])
    D, S = km._distances(X)
    # distances 5, 8, 5: 18 over the 3 distinct pairs, 36 over the 9 entries of the matrix
    assert km.rbf_sigma(D, 15.0) == pytest.approx(15.0 * 18.0 / 3.0)
    assert km.rbf_sigma(D, 15.0, "pairs") == pytest.approx(15.0 * 6.0)
    assert km.rbf_sigma(D, 15.0, "matrix") == pytest.approx(15.0 * 36.0 / 9.0)
    np.testing.assert_allclose(S, D**2)
    X1, y1, X2, y2, Xt = small_problem(0)
    _, _, _, info = kema(X1, y1, X2, y2, Xt, return_info=True)
    # the released code's 15 * mean(pdist(X)), per domain
    assert info["sigmas"][0] == pytest.approx(15.0 * scipy.spatial.distance.pdist(X1).mean(), rel=1e-12)
    assert info["sigmas"][1] == pytest.approx(15.0 * scipy.spatial.distance.pdist(X2).mean(), rel=1e-12)
    _, _, _, full = kema(X1, y1, X2, y2, Xt, sigma_mean="matrix", return_info=True)
    D1 = scipy.spatial.distance.cdist(X1, X1)
    assert full["sigmas"][0] == pytest.approx(15.0 * D1.sum() / X1.shape[0] ** 2, rel=1e-12)
    assert full["sigmas"][0] == pytest.approx(info["sigmas"][0] * (len(X1) - 1) / len(X1), rel=1e-12)
    with pytest.raises(ValueError, match="sigma_mean"):
        kema(X1, y1, X2, y2, Xt, sigma_mean="rows")


def test_class_mean_correlations_known_answers():
    rng = np.random.default_rng(0)
    y1 = np.repeat(np.arange(6), 4)
    means = rng.normal(size=(6, 3))
    Z1 = means[y1] + 0.01 * rng.normal(size=(24, 3))
    y2 = np.repeat(np.arange(4), 3)  # classes 0-3 shared; 4, 5 only in domain 1
    Z2 = means[y2] * np.array([2.0, -1.0, 1.0]) + [5.0, 0.0, 0.0]
    Z2[:, 2] = 7.0  # a constant column: no correlation defined
    c = km.class_mean_correlations(Z1, y1, Z2, y2)
    assert c[0] == pytest.approx(1.0, abs=1e-3) and c[1] == pytest.approx(-1.0, abs=1e-3)
    assert np.isnan(c[2])
    # the sign alignment flips exactly the anti-aligned column
    np.testing.assert_array_equal(km.sign_alignment(Z1, y1, Z2, y2)[:2], [1.0, -1.0])
    assert np.all(np.isnan(km.class_mean_correlations(Z1, y1, Z2[:3], y2[:3])))  # one shared class


# ----------------------------------------------------------------------------- outputs
def test_zscore_conventions_and_test_uses_target_statistics():
    X1, y1, X2, y2, Xt = small_problem(1)
    Z1, Z2, Zt, info = kema(X1, y1, X2, y2, Xt, return_info=True)
    for Z in (Z1, Z2):
        np.testing.assert_allclose(Z.mean(axis=0), 0, atol=1e-10)
        np.testing.assert_allclose(Z.std(axis=0, ddof=1), 1, rtol=1e-10)
    P1, P2, Pt = info["projections"]
    np.testing.assert_allclose(Zt, (Pt - P2.mean(0)) / P2.std(0, ddof=1), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(Z1, (P1 - P1.mean(0)) / P1.std(0, ddof=1), rtol=1e-10, atol=1e-10)
    m2, s2 = info["zscore"][1]
    np.testing.assert_array_equal(m2, P2.mean(0))
    assert not np.allclose(Zt.mean(axis=0), 0)  # not re-standardised with its own statistics
    # a zero std becomes 1
    mean, std = km.zscore_stats(np.array([[1.0, 2.0], [1.0, 4.0], [1.0, 9.0]]))
    np.testing.assert_array_equal(mean[0], 1.0)
    assert std[0] == 1.0 and std[1] == pytest.approx(np.std([2, 4, 9], ddof=1))


def test_output_shapes_dims_ranks_eigenvalues_dtype():
    X1, y1, X2, y2, Xt = (a.astype(np.float32) if a.dtype.kind == "f" else a for a in small_problem(2))
    Z1, Z2, Zt, info = kema(X1, y1, X2, y2, Xt, return_info=True)
    nV = info["n_components"]
    assert Z1.shape == (30, nV) and Z2.shape == (20, nV) and Zt.shape == (7, nV)
    assert all(z.dtype == np.float64 for z in (Z1, Z2, Zt, info["eigenvalues"]))
    r = info["ranks"]
    assert 1 <= nV <= min(100, r["KAK"], r["KBK"])
    assert nV == min(100, r["KAK"], r["KBK"])
    lam = info["eigenvalues"]
    assert lam.shape == (nV,) and np.all(np.diff(lam) >= 0)
    _, _, _, info3 = kema(X1, y1, X2, y2, Xt, n_components=3, return_info=True)
    assert info3["n_components"] == 3
    np.testing.assert_allclose(info3["eigenvalues"], lam[:3], rtol=1e-6)


def test_paper_size_uses_at_most_100_dims():
    rng = np.random.default_rng(0)
    means = rng.normal(size=(15, 100))
    y1, y2 = np.arange(300) % 15, np.arange(200) % 10
    X1 = means[y1] + rng.normal(size=(300, 100))
    X2 = 2 * means[y2] + rng.normal(size=(200, 100))
    Z1, Z2, Zt, info = kema(X1, y1, X2, y2, X2[:5], return_info=True)
    assert Z1.shape == (300, 100) and info["n_components"] == 100
    assert min(info["ranks"].values()) > 100


def test_labels_are_any_integers():
    X1, y1, X2, y2, Xt = small_problem(4)
    ref = kema(X1, y1, X2, y2, Xt)
    relabel = {c: v for c, v in zip(range(5), (1000, -3, 42, 0, 7))}  # a bijection, any order
    out = kema(X1, np.vectorize(relabel.get)(y1), X2, np.vectorize(relabel.get)(y2), Xt)
    for a, b in zip(ref, out):
        np.testing.assert_array_equal(a, b)
    _, _, _, info = kema(X1, y1 + 100, X2, y2 + 100, Xt, return_info=True)
    np.testing.assert_array_equal(info["classes"], np.arange(100, 105))


def test_small_domain_is_duplicated_and_outputs_keep_original_rows():
    X1, y1, X2, y2, Xt = small_problem(7)
    X2s, y2s = X2[:8], y2[:8]
    Z1, Z2, Zt, info = kema(X1, y1, X2s, y2s, Xt, rng=123, return_info=True)
    assert Z1.shape[0] == 30 and Z2.shape[0] == 8 and Zt.shape[0] == 7
    pad1, pad2 = info["pad_index"]
    assert pad1.size == 0 and pad2.size == 3 and np.all((pad2 >= 0) & (pad2 < 8))
    P2 = info["projections"][1]
    assert P2.shape[0] == 11
    np.testing.assert_allclose(P2[8:], P2[pad2], rtol=1e-9, atol=1e-12)  # duplicates project alike
    again = kema(X1, y1, X2s, y2s, Xt, rng=np.random.default_rng(123))
    for a, b in zip((Z1, Z2, Zt), again):
        np.testing.assert_array_equal(a, b)
    # different seeds draw different rows
    pads = {tuple(kema(X1, y1, X2s, y2s, Xt, rng=s, return_info=True)[3]["pad_index"][1]) for s in range(6)}
    assert len(pads) > 1
    # default rng is deterministic too
    np.testing.assert_array_equal(kema(X1, y1, X2s, y2s, Xt)[1], kema(X1, y1, X2s, y2s, Xt)[1])


def test_bad_input_raises_one_clear_error():
    X1, y1, X2, y2, Xt = small_problem(0)
    with pytest.raises(ValueError, match="X2: expected 4 columns"):
        kema(X1, y1, X2[:, :3], y2, Xt)
    with pytest.raises(ValueError, match="y1: expected 30 labels"):
        kema(X1, y1[:-1], X2, y2, Xt)
    with pytest.raises(ValueError, match="X2_test: contains NaN"):
        kema(X1, y1, X2, y2, np.full((2, 4), np.nan))
    with pytest.raises(ValueError, match="min_rows"):
        kema(X1, y1, X2, y2, Xt, min_rows=10)
    with pytest.raises(ValueError, match="mu"):
        kema(X1, y1, X2, y2, Xt, mu=1.5)
    with pytest.raises(ValueError, match="two distinct classes"):
        kema(X1, np.zeros(30, int), X2, np.zeros(20, int), Xt)
    with pytest.raises(ValueError, match="y2: labels must be integers"):
        kema(X1, y1, X2, y2 + 0.5, Xt)


# ----------------------------------------------------------------------------- reference
def reference_kema(X1, Y1, X2, Y2, X2t, sigma_scale=15.0, k=10, mu=0.5, NF=100):
    """docs/kema.md step by step, the slow obvious way (labels already 1-based); the kernel
    width from the mean distance over distinct pairs."""

    def dist(A, B):
        return np.array([[np.sqrt(np.sum((a - b) ** 2)) for b in B] for a in A])

    def laplacian(M):
        return np.diag(M.sum(axis=1)) - M

    def mrank(M):
        s = np.linalg.svd(M, compute_uv=False)
        return int(np.sum(s > max(M.shape) * np.spacing(s.max())))

    D1, D2 = dist(X1, X1), dist(X2, X2)

    def pairs_mean(D):
        return np.mean([D[i, j] for i in range(len(D)) for j in range(i + 1, len(D))])

    s1, s2 = sigma_scale * pairs_mean(D1), sigma_scale * pairs_mean(D2)
    K1, K2 = np.exp(-(D1**2) / (2 * s1**2)), np.exp(-(D2**2) / (2 * s2**2))
    KT = np.exp(-(dist(X2, X2t) ** 2) / (2 * s2**2))
    K = scipy.linalg.block_diag(K1, K2)
    W = scipy.linalg.block_diag(literal_knn_graph(D1, k), literal_knn_graph(D2, k))
    Y = np.r_[Y1, Y2]
    n = Y.size
    Ws, Wd = np.zeros((n, n)), np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            if Y[i] > 0 and Y[j] > 0:
                Ws[i, j] = Y[i] == Y[j]
                Wd[i, j] = Y[i] != Y[j]
    Ws *= W.sum() / Ws.sum()
    Wd *= W.sum() / Wd.sum()
    A = (1 - mu) * laplacian(W) + mu * laplacian(Ws)
    B = laplacian(Wd)
    KAK, KBK = K @ A @ K, K @ B @ K
    n_eig = min(mrank(KAK), mrank(KBK))
    Bs = (KBK + KBK.T) / 2
    r = mrank(Bs)
    w, V = np.linalg.eig(Bs)
    V = np.real(V[:, np.argsort(-np.abs(w))[:r]])
    Ar, Br = V.T @ KAK @ V, V.T @ Bs @ V
    lam, u = scipy.linalg.eig(Ar, Br)  # general QZ, no symmetry assumed
    lam, u = np.real(lam), np.real(u)
    for j in range(u.shape[1]):
        u[:, j] /= np.sqrt(u[:, j] @ Br @ u[:, j])
    top = np.argsort(-np.abs(lam))[:n_eig]
    order = top[np.argsort(lam[top])]
    nV = min(NF, mrank(KBK), mrank(KAK))
    lam, U = lam[order][:nV], (V @ u[:, order])[:, :nV]
    n1 = X1.shape[0]
    P1, P2, Pt = K1 @ U[:n1], K2 @ U[n1:], KT.T @ U[n1:]
    m1, sd1 = P1.mean(0), P1.std(0, ddof=1)
    m2, sd2 = P2.mean(0), P2.std(0, ddof=1)
    return lam, ((P1 - m1) / sd1, (P2 - m2) / sd2, (Pt - m2) / sd2), (P1, P2, Pt)


def test_matches_step_by_step_reference_well_conditioned():
    # a narrow kernel (0.3 x mean distance): the pencil is well conditioned, so the two
    # computations agree to rounding where the result is unique
    X1, y1, X2, y2, Xt = small_problem(8, n1=26, n2=18, d=3)
    lam, (R1, R2, Rt), (Q1, Q2, Qt) = reference_kema(X1, y1 + 1, X2, y2 + 1, Xt, sigma_scale=0.3)
    Z1, Z2, Zt, info = kema(X1, y1, X2, y2, Xt, sigma_scale=0.3, return_info=True)
    np.testing.assert_allclose(info["eigenvalues"], lam, rtol=1e-9)
    P1, P2, Pt = info["projections"]
    # eigenvectors are unique (up to a sign shared by both domains) for simple eigenvalues
    gap = np.minimum(np.r_[np.inf, np.diff(lam)], np.r_[np.diff(lam), np.inf]) / lam
    simple = gap > 1e-3
    assert simple.sum() >= 10
    s = np.sign(np.sum(P1 * Q1, axis=0))
    for P, Q in ((P1, Q1), (P2, Q2), (Pt, Qt)):
        np.testing.assert_allclose((P * s)[:, simple], Q[:, simple], atol=1e-9 * np.abs(Q).max())
    # z-scores too, where the target projection is not rounding noise (domain-1-only vectors)
    live = simple & (Q2.std(axis=0) > 1e-8 * Q2.std(axis=0).max())
    for Z, R in ((Z1, R1), (Z2, R2), (Zt, Rt)):
        np.testing.assert_allclose((Z * s)[:, live], R[:, live], atol=1e-6)


def test_matches_step_by_step_reference_paper_kernel():
    # the paper's 15 x mean distance: fragile, compare as docs/kema.md's oracle tolerance says
    X1, y1, X2, y2, Xt = small_problem(8, n1=26, n2=18, d=3)
    lam, (R1, R2, Rt), _ = reference_kema(X1, y1 + 1, X2, y2 + 1, Xt)
    Z1, Z2, Zt, info = kema(X1, y1, X2, y2, Xt, return_info=True)
    assert Z1.shape == R1.shape and Zt.shape == Rt.shape
    np.testing.assert_allclose(info["eigenvalues"], lam, rtol=1e-3)
    for Z, R in ((Z1, R1), (Z2, R2), (Zt, Rt)):
        corr = np.abs([np.corrcoef(Z[:, j], R[:, j])[0, 1] for j in range(Z.shape[1])])
        assert np.mean(corr > 0.99) >= 0.95


# ----------------------------------------------------------------------------- timing
def test_kema_timing_reports_median_seconds():
    out = kema_timing(n1=60, n2=40, d=20, repeats=3)
    assert out["repeats"] == 3 and len(out["times_s"]) == 3
    assert out["median_s"] == pytest.approx(float(np.median(out["times_s"])))
    assert out["blas_threads"] == 1
    assert 0 < out["median_s"] < 1.0

import numpy as np
import pytest
import torch

from tooltransfer.evaluation import classify
from tooltransfer.methods.stacked import init_mlp
from tooltransfer.standardize import standardizer


def gaussian_classes(rng, n_classes, D, n_per, spread=10.0, noise=1.0, labels=None):
    means = rng.normal(scale=spread, size=(n_classes, D))
    y = np.repeat(np.arange(n_classes), n_per)
    X = means[y] + rng.normal(scale=noise, size=(len(y), D))
    if labels is not None:
        y = np.asarray(labels)[y]
    return X, y, means


# AdaBoost's stumps cannot split four blocks of classes: it has its own two-class test below
@pytest.mark.parametrize("kind", [k for k in classify.KINDS if k != "ab"])
def test_well_separated_classes_are_recognised(kind):
    rng = np.random.default_rng(0)
    X, y, means = gaussian_classes(rng, 4, 6, 20, labels=["d", "a", "c", "b"])
    Xt = np.repeat(means, 3, axis=0) + rng.normal(size=(12, 6))
    yt = np.repeat(np.array(["d", "a", "c", "b"]), 3)
    (pred,) = classify.fit_predict(kind, [(X, y)], [Xt], [3])
    np.testing.assert_array_equal(pred.classes, ["a", "b", "c", "d"])
    assert pred.proba.shape == (12, 4)
    np.testing.assert_allclose(pred.proba.sum(axis=1), 1.0)
    assert pred.train_accuracy == 1.0
    np.testing.assert_array_equal(pred.predict(), yt)


def test_an_mlp_classifier_computes_the_same_bits_whatever_trains_beside_it():
    """Known answer: an entry trained alone, beside one entry of its stack width or beside five
    of other widths and row counts gives bitwise the same probabilities and training accuracy
    (so adding a method to a run changes no other method's cell)."""
    rng = np.random.default_rng(7)
    y = np.repeat(np.arange(5), 8)
    sets = [(rng.normal(size=(40, d)), y) for d in (10, 12, 300, 3, 16)] + [(rng.normal(size=(30, 10)), y[:30])]
    tests = [rng.normal(size=(7, X.shape[1])) for X, _ in sets]
    kw = dict(mlp_hidden=32, mlp_lr=1e-2, mlp_epochs=30, mlp_batch_size=16)
    (alone,) = classify.fit_predict("mlp", sets[:1], tests[:1], [1], **kw)
    assert classify.stack_width(10) == classify.stack_width(12) == classify.stack_width(16) == 16
    for k in (2, 6):
        beside = classify.fit_predict("mlp", sets[:k], tests[:k], [1, *range(2, k + 1)], **kw)[0]
        assert np.array_equal(beside.proba, alone.proba) and beside.train_accuracy == alone.train_accuracy


@pytest.mark.parametrize("kind", ["mlp", "svm"])
def test_test_rows_use_the_training_statistics(kind):
    # two objects at x = -3 and x = +3 (feature 2 is noise); the test set holds object 0 only,
    # so standardising it with its own statistics would move it to the middle
    rng = np.random.default_rng(1)
    y = np.repeat([0, 1], 30)
    X = (
        np.column_stack([np.where(y == 0, -3.0, 3.0) + rng.normal(scale=0.3, size=60), rng.normal(size=60)]) * 50.0
        + 1000.0
    )
    test = X[y == 0][:10]
    kw = dict(mlp_epochs=200)
    (p,) = classify.fit_predict(kind, [(X, y)], [test], [0], **kw)
    assert np.all(p.predict() == 0)
    # moving the test rows by the distance between the objects flips every prediction
    (q,) = classify.fit_predict(kind, [(X, y)], [test + [300.0, 0.0]], [0], **kw)
    assert np.all(q.predict() == 1)


def naive_mlp(X, y, n_classes, seed, *, hidden, lr, epochs, batch):
    """The textbook loop: nn.Sequential + CrossEntropyLoss + torch.optim.Adam, fp32."""
    (w1, b1), (w2, b2) = init_mlp(torch.Generator().manual_seed(seed), [X.shape[1], hidden, n_classes])
    net = torch.nn.Sequential(torch.nn.Linear(X.shape[1], hidden), torch.nn.ReLU(), torch.nn.Linear(hidden, n_classes))
    with torch.no_grad():
        for lin, (w, b) in zip((net[0], net[2]), ((w1, b1), (w2, b2))):
            lin.weight.copy_(w)
            lin.bias.copy_(b)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    Xt = torch.tensor(X, dtype=torch.float32)
    yt = torch.tensor(y)
    rng = np.random.default_rng(seed)
    for _ in range(epochs):
        order = torch.from_numpy(rng.permutation(len(X)))
        for s in range(0, len(X), batch):
            i = order[s : s + batch]
            opt.zero_grad()
            torch.nn.functional.cross_entropy(net(Xt[i]), yt[i]).backward()
            opt.step()
    return net


def test_mlp_equals_the_naive_pytorch_loop():
    rng = np.random.default_rng(2)
    X, y, _ = gaussian_classes(rng, 3, 5, 15, spread=1.0)
    Xtest = rng.normal(size=(7, 5))
    kw = dict(hidden=8, lr=1e-2, epochs=5, batch=16)
    (p,) = classify.fit_predict(
        "mlp", [(X, y)], [Xtest], [9], standardize=False, mlp_hidden=8, mlp_lr=1e-2, mlp_epochs=5, mlp_batch_size=16
    )
    net = naive_mlp(X, y, 3, 9, **kw)
    expected = torch.softmax(net(torch.tensor(Xtest, dtype=torch.float32)), dim=1).detach().numpy()
    np.testing.assert_allclose(p.proba, expected, atol=1e-5)


def test_batched_mlp_equals_one_by_one():
    """Entries with different widths, numbers of classes and rows train together exactly."""
    rng = np.random.default_rng(3)
    sets, tests = [], []
    for n_classes, D, n_per in ((3, 6, 10), (2, 4, 15), (4, 3, 10), (2, 5, 10)):
        X, y, _ = gaussian_classes(rng, n_classes, D, n_per, spread=1.0)
        sets.append((X, y))
        tests.append(rng.normal(size=(5, D)))
    seeds = [10, 11, 12, 13]
    kw = dict(mlp_hidden=16, mlp_lr=1e-2, mlp_epochs=6, mlp_batch_size=8)
    stacked = classify.fit_predict("mlp", sets, tests, seeds, **kw)
    for s, t, seed, p in zip(sets, tests, seeds, stacked):
        (alone,) = classify.fit_predict("mlp", [s], [t], [seed], **kw)
        np.testing.assert_allclose(p.proba, alone.proba, rtol=1e-4, atol=1e-6)
        assert p.train_accuracy == alone.train_accuracy
        assert p.proba.shape == (5, len(np.unique(s[1])))


@pytest.mark.parametrize("kind", ["mlp", "svm"])
def test_seeded_and_deterministic(kind):
    rng = np.random.default_rng(4)
    X, y, _ = gaussian_classes(rng, 3, 4, 10, spread=1.0)
    Xt = rng.normal(size=(6, 4))
    kw = dict(mlp_epochs=5, mlp_lr=1e-2)
    a = classify.fit_predict(kind, [(X, y), (X, y)], [Xt, Xt], [1, 2], **kw)
    b = classify.fit_predict(kind, [(X, y), (X, y)], [Xt, Xt], [1, 2], **kw)
    for u, v in zip(a, b):
        np.testing.assert_array_equal(u.proba, v.proba)
    if kind == "mlp":  # the seed decides the initial weights and the batch order
        assert not np.allclose(a[0].proba, a[1].proba)


def test_bad_inputs():
    X, y = np.zeros((4, 2)), np.array([0, 0, 1, 1])
    with pytest.raises(ValueError, match="kind: 'xgb' is not a classifier"):
        classify.fit_predict("xgb", [(X, y)], [X], [0])
    with pytest.raises(ValueError, match="'svm_gamma' is no classifier setting"):
        classify.fit_predict("svm", [(X, y)], [X], [0], svm_gamma=1.0)
    with pytest.raises(ValueError, match="knn.n_neighbors: 5 exceeds the 4 training rows"):
        classify.fit_predict("knn", [(X, y)], [X], [0], knn_n_neighbors=5)
    with pytest.raises(ValueError, match="single class"):
        classify.fit_predict("mlp", [(X, np.zeros(4))], [X], [0])
    with pytest.raises(ValueError, match="test_X"):
        classify.fit_predict("svm", [(X, y)], [X[:, :1]], [0])
    with pytest.raises(ValueError, match="entries"):
        classify.fit_predict("svm", [(X, y)], [X, X], [0])
    with pytest.raises(ValueError, match="labels"):
        classify.fit_predict("mlp", [(X, y[:3])], [X], [0])
    with pytest.raises(ValueError, match="rows"):
        classify.fit_mlp_stack([X, X[:3]], [y, y[:3]], [2, 2], [0, 1], epochs=1)


def test_standardizer_zero_std_becomes_one():
    X = np.array([[1.0, 5.0], [3.0, 5.0]])
    mean, std = standardizer(X)
    np.testing.assert_array_equal(mean, [2.0, 5.0])
    np.testing.assert_array_equal(std, [1.0, 1.0])


def test_registry_names_the_harness_classifiers():
    assert classify.LABELS == {
        "mlp": "MLP",
        "svm": "SVM-RBF",
        "svm-lin": "SVM-LIN",
        "knn": "KNN",
        "dt": "DT",
        "rf": "RF",
        "ab": "AB",
        "gn": "GN",
    }
    # the harness's settings (scikit-learn 1.2 defaults where it set none)
    assert classify.SECTIONS["knn"] == {"n_neighbors": 1}
    assert classify.SECTIONS["rf"]["n_estimators"] == 100 and classify.SECTIONS["ab"]["n_estimators"] == 50
    svc = classify.REGISTRY["svm-lin"].build(2**40 + 5, C=2.0)
    assert (svc.kernel, svc.gamma, svc.C, svc.probability, svc.random_state) == ("linear", "auto", 2.0, True, 5)


def test_settings_take_their_own_section_and_ignore_the_others():
    opts = {"svm_C": 3.0, "mlp_epochs": 7, "knn_n_neighbors": 2}
    assert classify.settings("svm-lin", opts) == {"C": 3.0, "train_accuracy": "proba"}
    assert classify.settings("knn", opts) == {"n_neighbors": 2}
    assert classify.settings("gn", {}) == {"var_smoothing": 1e-9}
    assert classify.settings("mlp", opts)["epochs"] == 7


def test_knn_predicts_the_nearest_training_row():
    rng = np.random.default_rng(5)
    X, y = rng.normal(size=(30, 4)), rng.integers(0, 3, 30)
    Xt = rng.normal(size=(9, 4))
    (p,) = classify.fit_predict("knn", [(X, y)], [np.vstack([X, Xt])], [0], standardize=False)
    # on its own training rows a 1-NN is exact; a test row takes its nearest row's label
    nearest = np.argmin(((Xt[:, None, :] - X[None]) ** 2).sum(-1), axis=1)
    np.testing.assert_array_equal(p.predict(), np.concatenate([y, y[nearest]]))
    assert set(np.unique(p.proba)) == {0.0, 1.0} and p.train_accuracy == 1.0


def test_fully_grown_trees_and_1nn_memorise_random_labels_naive_bayes_does_not():
    rng = np.random.default_rng(6)
    X, y = rng.normal(size=(60, 3)), rng.integers(0, 4, 60)
    for kind in ("dt", "knn"):
        (p,) = classify.fit_predict(kind, [(X, y)], [X], [1])
        assert p.train_accuracy == 1.0
        np.testing.assert_array_equal(p.predict(), y)
    (g,) = classify.fit_predict("gn", [(X, y)], [X], [1])
    assert g.train_accuracy < 0.8
    # a depth-1 tree cannot memorise four labels
    (d,) = classify.fit_predict("dt", [(X, y)], [X], [1], dt_max_depth=1)
    assert d.train_accuracy <= 0.5


def test_gaussian_nb_equals_its_closed_form():
    rng = np.random.default_rng(7)
    X, y = rng.normal(size=(40, 3)) * [1.0, 2.0, 0.5], np.repeat([0, 1, 2, 3], 10)
    X += y[:, None] * 0.7
    Xt = rng.normal(size=(6, 3))
    (p,) = classify.fit_predict("gn", [(X, y)], [Xt], [0], standardize=False, gn_var_smoothing=1e-3)
    eps = 1e-3 * X.var(axis=0).max()
    jll = []
    for c in range(4):
        mu, var = X[y == c].mean(axis=0), X[y == c].var(axis=0) + eps
        jll.append(np.log(0.25) - 0.5 * np.log(2 * np.pi * var).sum() - 0.5 * ((Xt - mu) ** 2 / var).sum(axis=1))
    jll = np.array(jll).T
    expected = np.exp(jll - jll.max(axis=1, keepdims=True))
    np.testing.assert_allclose(p.proba, expected / expected.sum(axis=1, keepdims=True), rtol=1e-8)


def test_rbf_svm_separates_xor_and_the_linear_one_cannot():
    rng = np.random.default_rng(8)
    corners = np.array([[-1, -1], [1, 1], [-1, 1], [1, -1]], dtype=float)
    y = np.repeat([0, 0, 1, 1], 15)
    X = np.repeat(corners, 15, axis=0) + rng.normal(scale=0.1, size=(60, 2))
    (rbf,) = classify.fit_predict("svm", [(X, y)], [corners], [0])
    (lin,) = classify.fit_predict("svm-lin", [(X, y)], [corners], [0])
    assert rbf.train_accuracy == 1.0
    np.testing.assert_array_equal(rbf.predict(), [0, 0, 1, 1])
    assert lin.train_accuracy <= 0.75


def test_adaboost_separates_two_classes():
    rng = np.random.default_rng(9)
    y = np.repeat([0, 1], 20)
    X = np.column_stack([np.where(y == 0, -2.0, 2.0) + rng.normal(scale=0.3, size=40), rng.normal(size=40)])
    (p,) = classify.fit_predict("ab", [(X, y)], [[[-2.0, 0.0], [2.0, 0.0]]], [0])
    assert p.train_accuracy == 1.0
    np.testing.assert_array_equal(p.predict(), [0, 1])


@pytest.mark.parametrize("kind", ["dt", "rf", "ab"])
def test_seeded_scikit_learn_classifiers_are_reproducible(kind):
    rng = np.random.default_rng(10)
    X, y = rng.normal(size=(40, 5)), rng.integers(0, 3, 40)
    Xt = rng.normal(size=(20, 5))
    a = classify.fit_predict(kind, [(X, y)] * 2, [Xt] * 2, [1, 1], rf_n_estimators=10)
    b = classify.fit_predict(kind, [(X, y)], [Xt], [1], rf_n_estimators=10)
    np.testing.assert_array_equal(a[0].proba, a[1].proba)
    np.testing.assert_array_equal(a[0].proba, b[0].proba)
    if kind == "rf":  # bootstrap samples follow the seed
        (c,) = classify.fit_predict(kind, [(X, y)], [Xt], [2], rf_n_estimators=10)
        assert not np.allclose(a[0].proba, c.proba)


def test_rf_uses_its_number_of_trees():
    rng = np.random.default_rng(11)
    X, y = rng.normal(size=(40, 3)), rng.integers(0, 2, 40)
    Xt = rng.normal(size=(50, 3))
    (one,) = classify.fit_predict("rf", [(X, y)], [Xt], [0], rf_n_estimators=1)
    (many,) = classify.fit_predict("rf", [(X, y)], [Xt], [0], rf_n_estimators=40)
    # a single fully grown tree has pure leaves; 40 trees' votes give fractions in between
    assert set(np.unique(one.proba)) <= {0.0, 1.0}
    assert len(np.unique(many.proba)) > 2


def test_training_accuracy_is_the_argmax_of_the_probabilities():
    # the harness scores a classifier on its training rows with the rule it uses on test rows
    rng = np.random.default_rng(12)
    X, y = rng.normal(size=(30, 2)), rng.integers(0, 3, 30)
    for kind in ("svm", "gn", "rf"):
        (p,) = classify.fit_predict(kind, [(X, y)], [X], [4])
        assert p.train_accuracy == np.mean(p.predict() == y)


@pytest.mark.filterwarnings("ignore::FutureWarning")  # scikit-learn's notice on probability=True
def test_unstandardised_svm_is_scikit_learns_svc_on_the_raw_rows_and_its_weight_reads_predict_proba():
    from sklearn.svm import SVC

    rng = np.random.default_rng(4)
    X, y, _ = gaussian_classes(rng, 3, 5, 8, spread=1.0, noise=1.5)  # overlapping: training errors
    X = X * [1.0, 10.0, 100.0, 1.0, 1.0] + 40.0  # scales that standardising would change
    Xt = rng.normal(size=(6, 5)) * 3 + 40.0
    seed = 2**40 + 5
    svc = SVC(kernel="rbf", gamma="auto", probability=True, random_state=seed % 2**32).fit(X, y)
    (raw,) = classify.fit_predict("svm", [(X, y)], [Xt], [seed], standardize=False, svm_train_accuracy="proba")
    np.testing.assert_allclose(raw.proba, svc.predict_proba(Xt))
    assert raw.train_accuracy == np.mean(np.argmax(svc.predict_proba(X), axis=1) == y)
    (pred,) = classify.fit_predict("svm", [(X, y)], [Xt], [seed], standardize=False, svm_train_accuracy="predict")
    assert pred.train_accuracy == np.mean(svc.predict(X) == y)
    (std,) = classify.fit_predict("svm", [(X, y)], [Xt], [seed], svm_train_accuracy="proba")
    assert not np.allclose(std.proba, raw.proba)  # standardised inputs give another model
    with pytest.raises(ValueError, match="svm_train_accuracy"):
        classify.fit_predict("svm", [(X, y)], [Xt], [seed], svm_train_accuracy="decision")

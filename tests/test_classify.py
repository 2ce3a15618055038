import numpy as np
import pytest
import torch

from tooltransfer import classify
from tooltransfer.stacked import init_mlp


@pytest.fixture(autouse=True)
def one_thread():
    """Tiny models: one thread is faster and immune to other processes on the cores."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def gaussian_classes(rng, n_classes, D, n_per, spread=10.0, noise=1.0, labels=None):
    means = rng.normal(scale=spread, size=(n_classes, D))
    y = np.repeat(np.arange(n_classes), n_per)
    X = means[y] + rng.normal(scale=noise, size=(len(y), D))
    if labels is not None:
        y = np.asarray(labels)[y]
    return X, y, means


@pytest.mark.parametrize("kind", ["mlp", "svm"])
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
    with pytest.raises(ValueError, match="kind"):
        classify.fit_predict("knn", [(X, y)], [X], [0])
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
    mean, std = classify.standardizer(X)
    np.testing.assert_array_equal(mean, [2.0, 5.0])
    np.testing.assert_array_equal(std, [1.0, 1.0])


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
    (pred,) = classify.fit_predict("svm", [(X, y)], [Xt], [seed], standardize=False)
    assert pred.train_accuracy == np.mean(svc.predict(X) == y)
    (std,) = classify.fit_predict("svm", [(X, y)], [Xt], [seed], svm_train_accuracy="proba")
    assert not np.allclose(std.proba, raw.proba)  # standardised inputs give another model
    with pytest.raises(ValueError, match="svm_train_accuracy"):
        classify.fit_predict("svm", [(X, y)], [Xt], [seed], svm_train_accuracy="decision")

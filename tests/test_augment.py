import numpy as np

from tooltransfer.evaluation.augment import augment


def test_augment_appends_draws_from_each_labels_own_statistics():
    rng = np.random.default_rng(0)
    X = np.concatenate([rng.normal(0, 1, (8, 3)), rng.normal(100, 5, (8, 3))])
    y = np.repeat([3, 7], 8)
    Xa, ya = augment(X, y, 1000, rng=1)
    assert Xa.shape == (16 + 2000, 3) and ya.shape == (2016,)
    np.testing.assert_array_equal(Xa[:16], X)  # originals first, unchanged
    for c in (3, 7):
        extra = Xa[16:][ya[16:] == c]
        assert len(extra) == 1000
        np.testing.assert_allclose(extra.mean(0), X[y == c].mean(0), atol=4 * X[y == c].std(0).max() / 30)
        np.testing.assert_allclose(extra.std(0), X[y == c].std(0), rtol=0.1)


def test_augment_is_seeded_and_zero_extra_is_identity():
    X = np.arange(12.0).reshape(6, 2)
    y = np.array([0, 0, 0, 1, 1, 1])
    a, _ = augment(X, y, 5, rng=3)
    b, _ = augment(X, y, 5, rng=3)
    np.testing.assert_array_equal(a, b)
    X0, y0 = augment(X, y, 0, rng=3)
    np.testing.assert_array_equal(X0, X)
    np.testing.assert_array_equal(y0, y)


def test_constant_dimension_gives_constant_draws():
    X = np.column_stack([np.full(4, 2.5), np.arange(4.0)])
    Xa, _ = augment(X, np.zeros(4, int), 10, rng=0)
    assert np.all(Xa[:, 0] == 2.5)


def test_augment_only_the_given_labels_leaves_the_others_unaugmented():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(12, 2))
    y = np.repeat([0, 1, 2], 4)
    Xa, ya = augment(X, y, 5, rng=1, labels=[2, 0, 9])  # 9: absent, ignored
    np.testing.assert_array_equal(Xa[:12], X)
    np.testing.assert_array_equal(ya[12:], np.repeat([0, 2], 5))  # ascending label order
    # the same draws as augmenting those labels' rows alone
    keep = y != 1
    Xb, _ = augment(X[keep], y[keep], 5, rng=1)
    np.testing.assert_array_equal(Xa[12:], Xb[8:])

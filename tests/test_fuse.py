import numpy as np
import pytest

from tooltransfer.fuse import accuracy, fuse, fused_predict

P1 = np.array([[0.6, 0.3, 0.1], [0.2, 0.2, 0.6]])
P2 = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
P3 = np.array([[0.3, 0.6, 0.1], [0.5, 0.4, 0.1]])


def test_weights_normalised_and_zero_weight_dropped():
    # weights [1, 0, 0.5] -> P1 * 2/3 + P3 * 1/3; P2 ignored
    expected = np.array([[0.5, 0.4, 0.1], [0.3, 0.8 / 3, 1.3 / 3]])
    np.testing.assert_allclose(fuse([P1, P2, P3], [1, 0, 0.5]), expected)
    np.testing.assert_allclose(fuse([P1, P2, P3], [1, 0, 0.5]).sum(axis=1), 1.0)
    np.testing.assert_array_equal(fused_predict([P1, P2, P3], [1, 0, 0.5], ["a", "b", "c"]), ["a", "c"])


def test_scale_of_weights_does_not_matter():
    np.testing.assert_allclose(fuse([P1, P3], [0.2, 0.1]), fuse([P1, P3], [2.0, 1.0]))


def test_all_zero_weights_give_uniform_chance():
    np.testing.assert_allclose(fuse([P1, P2], [0, 0]), np.full((2, 3), 1 / 3))
    # uniform chance ties everywhere: the lowest class index wins
    np.testing.assert_array_equal(fused_predict([P1, P2], [0.0, 0.0], [3, 7, 9]), [3, 3])


def test_tie_goes_to_lowest_class_index():
    P = np.array([[0.2, 0.4, 0.4], [0.5, 0.5, 0.0]])
    np.testing.assert_array_equal(fused_predict([P], [1.0], np.array([10, 20, 30])), [20, 10])


def test_single_modality_is_returned_unchanged():
    np.testing.assert_allclose(fuse([P3], [0.7]), P3)


def test_accuracy():
    assert accuracy([1, 2, 3, 4], [1, 0, 3, 0]) == 0.5
    assert accuracy(np.array(["a", "b"]), np.array(["a", "b"])) == 1.0


@pytest.mark.parametrize(
    "probas, weights",
    [
        ([], []),
        ([P1, P2], [1.0]),
        ([P1, P2[:1]], [1.0, 1.0]),
        ([P1], [-1.0]),
        ([P1], [np.nan]),
    ],
)
def test_bad_input_raises(probas, weights):
    with pytest.raises(ValueError):
        fuse(probas, weights)


def test_bad_classes_and_labels_raise():
    with pytest.raises(ValueError, match="classes"):
        fused_predict([P1], [1.0], [0, 1])
    with pytest.raises(ValueError):
        accuracy([1, 2], [1])

import numpy as np
import pytest

from tooltransfer.evaluation import fuse as fusion
from tooltransfer.evaluation.fuse import accuracy, fuse, fused_accuracy, fused_predict, rule_weights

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


# P1 predicts [a, c], P2 [c, a], P3 [b, a]; the truth is [a, a]: test accuracies 0.5, 0.5, 0.5
Y = np.array(["a", "a"])
CLASSES = ["a", "b", "c"]


def test_rule_weights():
    np.testing.assert_array_equal(rule_weights("train_accuracy", [0.2, 0.0, 1.0]), [0.2, 0.0, 1.0])
    np.testing.assert_array_equal(rule_weights("uniform", [0.2, 0.0, 1.0]), [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(rule_weights("test_accuracy", [0.2, 0.0], [0.5, 0.25]), [0.5, 0.25])
    with pytest.raises(ValueError, match="needs each classifier's test accuracy"):
        rule_weights("test_accuracy", [0.2])
    with pytest.raises(ValueError, match="'vote' is not a fusion rule"):
        rule_weights("vote", [0.2])
    assert fusion.DEFAULT_RULE == "train_accuracy" and {"test_accuracy"} == fusion.OPTIMISTIC


def test_uniform_keeps_a_classifier_at_zero_training_accuracy():
    # by training accuracy P2 (weight 0) is dropped: [a, c] -> 1/2; uniformly P2 counts:
    # mean of P1, P2, P3 = [[0.3, 0.3, 0.4], [0.567, 0.2, 0.233]] -> [c, a] -> 1/2 as well, but
    # with P1 and P2 alone uniform gives [c, a] where training accuracy gives [a, c]
    assert fused_accuracy([P1, P2, P3], CLASSES, Y, [1.0, 0.0, 0.5]) == 0.5
    np.testing.assert_array_equal(fused_predict([P1, P2], rule_weights("uniform", [1.0, 0.0]), CLASSES), ["c", "a"])
    assert fused_accuracy([P1, P2], CLASSES, Y, [1.0, 0.0], "train_accuracy") == 0.5
    assert fused_accuracy([P1, P2], CLASSES, np.array(["c", "a"]), [1.0, 0.0], "uniform") == 1.0


def test_test_accuracy_rule_weights_by_each_classifiers_own_test_accuracy():
    # truth [b, a]: Q1 predicts [a, a] (test accuracy 0.5), Q2 [b, a] (1.0); training
    # accuracies 1.0 and 0.1 say the opposite
    q1 = np.array([[0.55, 0.45], [0.9, 0.1]])
    q2 = np.array([[0.4, 0.6], [0.6, 0.4]])
    y = np.array(["b", "a"])
    # weights 0.5, 1: row 0 = (0.275 + 0.4, 0.225 + 0.6) / 1.5 -> b
    assert fused_accuracy([q1, q2], ["a", "b"], y, [1.0, 0.1], "test_accuracy") == 1.0
    # weights 1, 0.1: row 0 = (0.55 + 0.04, 0.45 + 0.06) / 1.1 -> a
    assert fused_accuracy([q1, q2], ["a", "b"], y, [1.0, 0.1], "train_accuracy") == 0.5

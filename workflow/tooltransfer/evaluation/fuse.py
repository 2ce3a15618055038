"""Fusion of modalities (protocol §7): a weighted mean of the classifiers' class probabilities.

The fusion rules of the authors' harness, by the weight each classifier's probabilities get:

* ``train_accuracy`` (the protocol's, the default): its accuracy on its own training rows;
  classifiers at 0 are dropped, all at 0 gives uniform chance.
* ``uniform``: 1 each (every classifier counts, also one at 0 training accuracy).
* ``test_accuracy``: its accuracy on the test rows. It looks at the test labels, so it is an
  optimistic upper bound, not a result (:data:`OPTIMISTIC`); tables must say so.
"""

from __future__ import annotations

import numpy as np

RULES = ("train_accuracy", "uniform", "test_accuracy")
DEFAULT_RULE = "train_accuracy"
#: rules that look at the test labels (an upper bound, marked in every table)
OPTIMISTIC = frozenset({"test_accuracy"})
#: the records' ``modality`` of each rule's fused accuracy (the default's is plain "fused")
FUSED = "fused"


def fused_modality(rule: str) -> str:
    """``"fused"`` for the default rule, ``"fused:<rule>"`` for the others."""
    if rule not in RULES:
        raise ValueError(f"rule: {rule!r} is not a fusion rule; expected one of {list(RULES)}")
    return FUSED if rule == DEFAULT_RULE else f"{FUSED}:{rule}"


LABELS = {
    "train_accuracy": "weighted by training accuracy",
    "uniform": "uniform",
    "test_accuracy": "weighted by test accuracy (optimistic: uses the test labels)",
}


def rule_weights(rule: str, train_accuracy, test_accuracy=None) -> np.ndarray:
    """The fusion weights of ``rule`` for classifiers with these training / test accuracies."""
    if rule not in RULES:
        raise ValueError(f"rule: {rule!r} is not a fusion rule; expected one of {list(RULES)}")
    train = np.asarray(train_accuracy, dtype=np.float64)
    if rule == "uniform":
        return np.ones(len(train))
    if rule == "train_accuracy":
        return train
    if test_accuracy is None:
        raise ValueError("test_accuracy: the 'test_accuracy' rule needs each classifier's test accuracy")
    test = np.asarray(test_accuracy, dtype=np.float64)
    if test.shape != train.shape:
        raise ValueError(f"test_accuracy: {len(test)} accuracies for {len(train)} classifiers")
    return test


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


def fused_accuracy(probas, classes, y_test, train_accuracy, rule: str = DEFAULT_RULE) -> float:
    """Accuracy on ``y_test`` of the classifiers' probabilities fused by ``rule``.

    ``probas[k]`` (n_rows, n_classes) are classifier k's probabilities over ``classes`` and
    ``train_accuracy[k]`` its training accuracy; for ``test_accuracy`` each classifier's own
    test accuracy (argmax of its probabilities) is computed from ``y_test``.
    """
    classes = np.asarray(classes)
    test = None
    if rule == "test_accuracy":
        test = [accuracy(y_test, classes[np.argmax(np.asarray(p), axis=1)]) for p in probas]
    weights = rule_weights(rule, train_accuracy, test)
    return accuracy(y_test, fused_predict(probas, weights, classes))

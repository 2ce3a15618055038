"""Object classifiers of the protocol (§6): a one-hidden-layer MLP and an RBF SVM.

``fit_predict`` trains one classifier per entry (e.g. every condition × modality × repeat of a
projection) and returns each entry's class probabilities on its test rows and its accuracy on its
own training rows (the fusion weight). MLP entries train together as one stacked model
(:mod:`tooltransfer.stacked`), each exactly as it would alone: its seed gives its initial
weights and its batch order.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import torch

from .device import select_device, select_precision
from .stacked import StackedMLP, init_mlp, mlp_apply

KINDS = ("mlp", "svm")


@dataclass
class Prediction:
    """One entry's classifier output: ``proba[i, j]`` = P(test row i is ``classes[j]``)."""

    classes: np.ndarray  # sorted unique training labels
    proba: np.ndarray  # (n_test, n_classes)
    train_accuracy: float  # accuracy on its own (standardised) training rows

    def predict(self) -> np.ndarray:
        """Most probable class of each test row (lowest class index on ties)."""
        return self.classes[np.argmax(self.proba, axis=1)]


def standardizer(X_train: np.ndarray):
    """Per-dimension mean and std of the training rows (a zero std becomes 1)."""
    mean = X_train.mean(axis=0)
    std = X_train.std(axis=0)
    return mean, np.where(std > 0, std, 1.0)


def _check(train_sets, test_X, seeds):
    n = len(seeds)
    if n == 0:
        raise ValueError("seeds: no classifier to train")
    if len(train_sets) != n or len(test_X) != n:
        raise ValueError(f"train_sets/test_X: {len(train_sets)}/{len(test_X)} entries for {n} seeds")
    out = []
    for e, ((X, y), Xt) in enumerate(zip(train_sets, test_X)):
        X = np.asarray(X, dtype=np.float64)
        Xt = np.asarray(Xt, dtype=np.float64)
        y = np.asarray(y)
        if X.ndim != 2 or len(X) == 0:
            raise ValueError(f"train_sets[{e}]: X must be a non-empty 2-D array, got shape {X.shape}")
        if y.shape != (len(X),):
            raise ValueError(f"train_sets[{e}]: {len(y)} labels for {len(X)} rows")
        if Xt.ndim != 2 or Xt.shape[1] != X.shape[1]:
            raise ValueError(f"test_X[{e}]: expected (n, {X.shape[1]}) features, got shape {Xt.shape}")
        if not (np.isfinite(X).all() and np.isfinite(Xt).all()):
            raise ValueError(f"train_sets/test_X[{e}]: non-finite values")
        classes, y_idx = np.unique(y, return_inverse=True)
        if len(classes) < 2:
            raise ValueError(f"train_sets[{e}]: a single class ({classes[0]!r}); nothing to classify")
        out.append((X, y_idx, classes, Xt))
    return out


def _softmax(z: np.ndarray) -> np.ndarray:
    z = z - z.max(axis=1, keepdims=True)
    p = np.exp(z)
    return p / p.sum(axis=1, keepdims=True)


def fit_mlp_stack(
    X_train: list,
    y_train: list,
    n_classes: list,
    seeds: list,
    *,
    hidden: int = 100,
    lr: float = 1e-4,
    epochs: int = 500,
    batch_size: int = 32,
    device="auto",
    precision="fp32",
) -> list:
    """Train one softmax MLP ``D -> hidden (ReLU) -> n_classes`` per entry, all together.

    ``y_train[e]`` are class indices in ``0..n_classes[e]-1``; every entry must have the same
    number of training rows. Cross-entropy, Adam, mini-batches of ``batch_size`` (a fresh
    seeded permutation each epoch, last partial batch kept). Returns each entry's layers
    ``[(W (in, out), b), ...]`` as float32 arrays.
    """
    E = len(seeds)
    n = len(X_train[0])
    if any(len(X) != n for X in X_train):
        raise ValueError("X_train: entries have different numbers of rows; one stack needs equal rows")
    dev = select_device(device)
    dtype = select_precision(precision, dev)
    D = [X.shape[1] for X in X_train]
    X_all = np.zeros((E, n, max(D)), dtype=np.float32)
    for e in range(E):
        X_all[e, :, : D[e]] = X_train[e]
    X_dev = torch.from_numpy(X_all).to(device=dev, dtype=dtype)
    C = max(n_classes)
    Y = torch.from_numpy(np.stack([np.asarray(y, dtype=np.int64) for y in y_train])).to(dev)
    mask = torch.zeros(E, 1, C, device=dev)  # -inf on the padded classes of each entry
    for e, c in enumerate(n_classes):
        mask[e, 0, c:] = float("-inf")

    layers = [
        init_mlp(torch.Generator().manual_seed(int(s)), [D[e], hidden, n_classes[e]]) for e, s in enumerate(seeds)
    ]
    model = StackedMLP(layers, lr=lr, device=dev, dtype=dtype)
    rngs = [np.random.default_rng(s) for s in seeds]
    rows = torch.arange(E, device=dev)[:, None]
    with torch.no_grad():
        for _ in range(epochs):
            order = torch.from_numpy(np.stack([r.permutation(n) for r in rngs])).to(dev)
            for start in range(0, n, batch_size):
                idx = order[:, start : start + batch_size]
                b = idx.shape[1]
                logits, cache = model.forward(X_dev[rows, idx])
                p = torch.softmax(logits + mask, dim=-1)
                p.scatter_add_(2, Y.gather(1, idx).unsqueeze(-1), torch.full((E, b, 1), -1.0, device=dev))
                model.backward(p.div_(b), cache)  # d(mean cross-entropy)/d(logits)
                model.step()
    return model.export()


def fit_predict(
    kind: str,
    train_sets,
    test_X,
    seeds,
    *,
    standardize: bool = True,
    mlp_hidden: int = 100,
    mlp_lr: float = 1e-4,
    mlp_epochs: int = 500,
    mlp_batch_size: int = 32,
    svm_C: float = 1.0,
    svm_train_accuracy: str = "predict",
    device="auto",
    precision="fp32",
) -> list[Prediction]:
    """Train one ``kind`` ("mlp" | "svm") classifier per entry and predict its test rows.

    ``train_sets[e] = (X, y)``, ``test_X[e]`` its test rows, ``seeds[e]`` its seed. Inputs are
    standardised with the training rows' statistics (``standardize``). MLP: one hidden ReLU
    layer of ``mlp_hidden`` units, softmax output, Adam; entries with equal numbers of
    training rows train together in one stack. SVM: scikit-learn ``SVC(kernel="rbf",
    gamma="auto", C=svm_C, probability=True, random_state=seed)``; its training accuracy (the
    fusion weight) is that of ``SVC.predict`` (``svm_train_accuracy="predict"``) or of the most
    probable class of ``predict_proba`` (``"proba"``, as the authors' released code reads it).
    """
    if kind not in KINDS:
        raise ValueError(f"kind: {kind!r} is neither 'mlp' nor 'svm'")
    if svm_train_accuracy not in ("predict", "proba"):
        raise ValueError(f"svm_train_accuracy: {svm_train_accuracy!r} is neither 'predict' nor 'proba'")
    entries = _check(train_sets, test_X, seeds)
    prepared = []
    for X, y_idx, classes, Xt in entries:
        if standardize:
            mean, std = standardizer(X)
            X, Xt = (X - mean) / std, (Xt - mean) / std
        prepared.append((X, y_idx, classes, Xt))

    if kind == "svm":
        from sklearn.svm import SVC

        out = []
        for (X, y_idx, classes, Xt), seed in zip(prepared, seeds):
            # random_state must fit in 32 bits; the protocol's seeds are 63-bit
            svc = SVC(kernel="rbf", gamma="auto", C=svm_C, probability=True, random_state=int(seed) % (2**32))
            with warnings.catch_warnings():
                # scikit-learn 1.9 deprecates probability=True; the protocol specifies it
                warnings.filterwarnings("ignore", message=".*probability.*", category=FutureWarning)
                svc.fit(X, y_idx)
                proba = np.zeros((len(Xt), len(classes)))
                proba[:, svc.classes_] = svc.predict_proba(Xt)
                if svm_train_accuracy == "proba":
                    fitted = svc.classes_[np.argmax(svc.predict_proba(X), axis=1)]
                else:
                    fitted = svc.predict(X)
            acc = float(np.mean(fitted == y_idx))
            out.append(Prediction(classes=classes, proba=proba, train_accuracy=acc))
        return out

    out: list[Prediction | None] = [None] * len(prepared)
    by_rows: dict[int, list[int]] = {}
    for e, (X, *_rest) in enumerate(prepared):
        by_rows.setdefault(len(X), []).append(e)
    for group in by_rows.values():
        layers = fit_mlp_stack(
            [prepared[e][0] for e in group],
            [prepared[e][1] for e in group],
            [len(prepared[e][2]) for e in group],
            [seeds[e] for e in group],
            hidden=mlp_hidden,
            lr=mlp_lr,
            epochs=mlp_epochs,
            batch_size=mlp_batch_size,
            device=device,
            precision=precision,
        )
        for e, ls in zip(group, layers):
            X, y_idx, classes, Xt = prepared[e]
            acc = float(np.mean(np.argmax(mlp_apply(ls, X), axis=1) == y_idx))
            out[e] = Prediction(classes=classes, proba=_softmax(mlp_apply(ls, Xt)), train_accuracy=acc)
    return out

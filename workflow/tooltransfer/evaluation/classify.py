"""Object classifiers of the protocol (§6): the paper's MLP and the released harness's seven.

``fit_predict`` trains one classifier per entry (e.g. every condition × modality × repeat of a
projection) and returns each entry's class probabilities on its test rows and its accuracy on its
own training rows (the fusion weight). MLP entries train together as one stacked model
(:mod:`tooltransfer.methods.stacked`), each exactly as it would alone: its seed gives its initial
weights and its batch order. The others are scikit-learn estimators, one per entry, seeded.

:data:`REGISTRY` names every classifier by its config id (``mlp``, ``svm``, ``svm-lin``, ``knn``,
``dt``, ``rf``, ``ab``, ``gn``); ``label`` is the name the authors' harness gives it (``svm`` is
today's id of the harness's SVM-RBF). Each reads its settings from one config section.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..standardize import standardizer


def _seed32(seed) -> int:
    """scikit-learn's random_state must fit in 32 bits; the protocol's seeds are 63-bit."""
    return int(seed) % (2**32)


def _svc(kernel: str):
    def build(seed, C):
        from sklearn.svm import SVC

        return SVC(kernel=kernel, gamma="auto", C=C, probability=True, random_state=_seed32(seed))

    return build


def _knn(seed, n_neighbors):
    from sklearn.neighbors import KNeighborsClassifier

    return KNeighborsClassifier(n_neighbors=n_neighbors)


def _dt(seed, max_depth):
    from sklearn.tree import DecisionTreeClassifier

    return DecisionTreeClassifier(max_depth=max_depth, random_state=_seed32(seed))


def _rf(seed, n_estimators, max_depth):
    from sklearn.ensemble import RandomForestClassifier

    return RandomForestClassifier(n_estimators=n_estimators, max_depth=max_depth, random_state=_seed32(seed))


def _ab(seed, n_estimators, learning_rate):
    from sklearn.ensemble import AdaBoostClassifier

    return AdaBoostClassifier(n_estimators=n_estimators, learning_rate=learning_rate, random_state=_seed32(seed))


def _gn(seed, var_smoothing):
    from sklearn.naive_bayes import GaussianNB

    return GaussianNB(var_smoothing=var_smoothing)


@dataclass(frozen=True)
class ClassifierSpec:
    """One classifier: config id, the harness's name, its config section and settings."""

    name: str  # config id (``classifiers:`` entries, the records' ``classifier``)
    label: str  # the harness's name (tables)
    section: str  # config section holding its settings
    defaults: dict = field(default_factory=dict)  # its settings' defaults (the harness's values)
    build: Callable | None = None  # (seed, **settings) -> scikit-learn estimator; None: the MLP


# Defaults: the harness's settings (scikit-learn 1.2 defaults where it set none).
_SPECS = (
    ClassifierSpec("mlp", "MLP", "mlp", {"hidden": 100, "lr": 1e-4, "epochs": 500, "batch_size": 32}),
    ClassifierSpec("svm", "SVM-RBF", "svm", {"C": 1.0, "train_accuracy": "proba"}, _svc("rbf")),
    ClassifierSpec("svm-lin", "SVM-LIN", "svm", {"C": 1.0, "train_accuracy": "proba"}, _svc("linear")),
    ClassifierSpec("knn", "KNN", "knn", {"n_neighbors": 1}, _knn),
    ClassifierSpec("dt", "DT", "dt", {"max_depth": None}, _dt),
    ClassifierSpec("rf", "RF", "rf", {"n_estimators": 100, "max_depth": None}, _rf),
    ClassifierSpec("ab", "AB", "ab", {"n_estimators": 50, "learning_rate": 1.0}, _ab),
    ClassifierSpec("gn", "GN", "gn", {"var_smoothing": 1e-9}, _gn),
)
REGISTRY = {s.name: s for s in _SPECS}
KINDS = tuple(REGISTRY)
LABELS = {s.name: s.label for s in _SPECS}
#: every config section's settings and their defaults
SECTIONS = {s.section: s.defaults for s in _SPECS}


def spec(kind: str) -> ClassifierSpec:
    """The registry entry of ``kind``; ValueError naming the known ids otherwise."""
    try:
        return REGISTRY[kind]
    except (KeyError, TypeError):
        raise ValueError(f"kind: {kind!r} is not a classifier; expected one of {list(KINDS)}") from None


def settings(kind: str, options: dict) -> dict:
    """``kind``'s settings: its defaults updated by the ``<section>_<key>`` entries of ``options``.

    Entries of other sections are ignored (one options dict can serve every classifier); an
    unknown section or key raises ValueError naming it.
    """
    sp = spec(kind)
    out = dict(sp.defaults)
    for name, value in options.items():
        section, _, key = name.partition("_")
        if section not in SECTIONS or key not in SECTIONS[section]:
            raise ValueError(f"options: {name!r} is no classifier setting (<section>_<key>, e.g. 'svm_C')")
        if section == sp.section:
            out[key] = value
    return out


@dataclass
class Prediction:
    """One entry's classifier output: ``proba[i, j]`` = P(test row i is ``classes[j]``)."""

    classes: np.ndarray  # sorted unique training labels
    proba: np.ndarray  # (n_test, n_classes)
    train_accuracy: float  # accuracy on its own (standardised) training rows

    def predict(self) -> np.ndarray:
        """Most probable class of each test row (lowest class index on ties)."""
        return self.classes[np.argmax(self.proba, axis=1)]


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
    import torch  # here, so that the registry loads without torch (tables, planning)

    from ..device import select_device, select_precision
    from ..methods.stacked import FLAT_ALIGN, StackedMLP, init_mlp

    n = len(X_train[0])
    if any(len(X) != n for X in X_train):
        raise ValueError("X_train: entries have different numbers of rows; one stack needs equal rows")
    alone = len(seeds) == 1
    if alone:  # a stack of one computes in other kernels than a stack of many: a zero twin joins it
        X_train, y_train = [*X_train, np.zeros_like(X_train[0])], [*y_train, np.zeros_like(y_train[0])]
        n_classes, seeds = [*n_classes, n_classes[0]], [*seeds, 0]
    E = len(seeds)
    dev = select_device(device)
    dtype = select_precision(precision, dev)
    D = [X.shape[1] for X in X_train]
    width = stack_width(max(D))
    X_all = np.zeros((E, n, width), dtype=np.float32)
    for e in range(E):
        X_all[e, :, : D[e]] = X_train[e]
    X_dev = torch.from_numpy(X_all).to(device=dev, dtype=dtype)
    C = max(n_classes)
    Y = torch.from_numpy(np.stack([np.asarray(y, dtype=np.int64) for y in y_train])).to(dev)
    mask = torch.zeros(E, 1, C, device=dev)  # -inf on the padded classes of each entry
    for e, c in enumerate(n_classes):
        mask[e, 0, c:] = float("-inf")

    layers = []
    for e, s in enumerate(seeds):
        (W1, b1), *rest = init_mlp(torch.Generator().manual_seed(int(s)), [D[e], hidden, n_classes[e]])
        # zero weights on the padded input columns: they stay zero, and every entry computes
        # at the stack's width whatever the other entries' widths
        layers.append([(torch.nn.functional.pad(W1, (0, width - D[e])), b1), *rest])
    model = StackedMLP(layers, lr=lr, device=dev, dtype=dtype, flat_align=FLAT_ALIGN)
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
    out = [[(W[: D[e]], b) if i == 0 else (W, b) for i, (W, b) in enumerate(ls)] for e, ls in enumerate(model.export())]
    return out[:1] if alone else out


#: an MLP classifier stack computes at a multiple of this input width
STACK_WIDTH = 16


def stack_width(d: int) -> int:
    """The input width an entry of ``d`` features computes at in an MLP stack (``d`` rounded up
    to a multiple of :data:`STACK_WIDTH`): entries stack by their number of rows and this width,
    so a classifier's bits depend on its own rows alone, not on what else trains beside it."""
    return -(-int(d) // STACK_WIDTH) * STACK_WIDTH


def fit_predict(
    kind: str, train_sets, test_X, seeds, *, standardize: bool = True, device="auto", precision="fp32", **options
) -> list[Prediction]:
    """Train one ``kind`` classifier (a :data:`KINDS` id) per entry and predict its test rows.

    ``train_sets[e] = (X, y)``, ``test_X[e]`` its test rows, ``seeds[e]`` its seed; ``options``
    are settings as ``<section>_<key>`` (e.g. ``mlp_epochs=500``, ``svm_C=1.0``; see
    :func:`settings`). Inputs are standardised with the training rows' statistics
    (``standardize``). Every classifier's test prediction is the argmax of its probabilities, and
    its training accuracy (the fusion weight) is that of the same rule on its training rows, as
    in the harness (for the SVMs, ``svm_train_accuracy="predict"`` reads ``SVC.predict``
    instead: the ``equalized`` protocol's weight).

    * ``mlp``: one hidden ReLU layer of ``hidden`` units, softmax output, Adam; entries with
      equal numbers of training rows and equal :func:`stack_width` train together in one
      stack (an entry's answer is the same whatever else trains beside it).
    * ``svm`` / ``svm-lin``: ``SVC(kernel="rbf" | "linear", gamma="auto", C, probability=True)``.
    * ``knn``: ``KNeighborsClassifier(n_neighbors)``; ``dt``: ``DecisionTreeClassifier``;
      ``rf``: ``RandomForestClassifier``; ``ab``: ``AdaBoostClassifier`` (SAMME, the only
      algorithm of scikit-learn >= 1.6); ``gn``: ``GaussianNB``.

    Every seeded estimator gets ``random_state = seed mod 2**32``.
    """
    sp = spec(kind)
    opts = settings(kind, options)
    weight = opts.pop("train_accuracy", "proba")
    if weight not in ("proba", "predict"):
        raise ValueError(f"svm_train_accuracy: {weight!r} is neither 'proba' nor 'predict'")
    entries = _check(train_sets, test_X, seeds)
    prepared = []
    for X, y_idx, classes, Xt in entries:
        if standardize:
            mean, std = standardizer(X)
            X, Xt = (X - mean) / std, (Xt - mean) / std
        prepared.append((X, y_idx, classes, Xt))
    if sp.build is None:
        return _fit_mlp_entries(prepared, seeds, opts, device, precision)
    if kind == "knn":
        small = min(len(X) for X, *_ in prepared)
        if opts["n_neighbors"] > small:
            raise ValueError(f"knn.n_neighbors: {opts['n_neighbors']} exceeds the {small} training rows of an entry")

    out = []
    for (X, y_idx, classes, Xt), seed in zip(prepared, seeds):
        est = sp.build(seed, **opts)
        with warnings.catch_warnings():
            # scikit-learn 1.9 deprecates SVC(probability=True); the harness and protocol use it
            warnings.filterwarnings("ignore", message=".*probability.*", category=FutureWarning)
            est.fit(X, y_idx)
            proba = _proba(est, Xt, len(classes))
            fitted = est.predict(X) if weight == "predict" else np.argmax(_proba(est, X, len(classes)), axis=1)
        acc = float(np.mean(fitted == y_idx))
        out.append(Prediction(classes=classes, proba=proba, train_accuracy=acc))
    return out


def _proba(est, X, n_classes) -> np.ndarray:
    """``est.predict_proba(X)`` with one column per training class (absent ones 0)."""
    proba = np.zeros((len(X), n_classes))
    proba[:, est.classes_] = est.predict_proba(X)
    return proba


def _fit_mlp_entries(prepared, seeds, opts, device, precision) -> list[Prediction]:
    from ..methods.stacked import mlp_apply

    out: list[Prediction | None] = [None] * len(prepared)
    stacks: dict[tuple, list[int]] = {}
    for e, (X, *_rest) in enumerate(prepared):
        stacks.setdefault((len(X), stack_width(X.shape[1])), []).append(e)
    for group in stacks.values():
        layers = fit_mlp_stack(
            [prepared[e][0] for e in group],
            [prepared[e][1] for e in group],
            [len(prepared[e][2]) for e in group],
            [seeds[e] for e in group],
            device=device,
            precision=precision,
            **opts,
        )
        for e, ls in zip(group, layers):
            X, y_idx, classes, Xt = prepared[e]
            acc = float(np.mean(np.argmax(mlp_apply(ls, X), axis=1) == y_idx))
            out[e] = Prediction(classes=classes, proba=_softmax(mlp_apply(ls, Xt)), train_accuracy=acc)
    return out

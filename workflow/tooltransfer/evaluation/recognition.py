"""Table I (docs/protocol.md): object recognition within each context, 5-fold cross-validation
over trials, an MLP per modality fused by training accuracy; and the all-behaviors fusion of a
tool. Nothing here reads or writes files.
"""

from __future__ import annotations

from itertools import product

import numpy as np

from . import fuse
from .augment import augment
from .classification import _fit_classifiers, _fused_accuracy
from .params import ProtocolParams
from .rows import _labels
from .splits import stable_seed, trial_folds


def recognize_context(
    data, *, modalities, params: ProtocolParams, context: str, augment_train=True, device="auto"
) -> dict:
    """Table I for one context: 5-fold CV over trials, MLP per modality, fused by training accuracy.

    Returns records per fold and modality plus, for the all-behaviors fusion, each fold's test
    rows, their labels, per-modality probabilities and training accuracies.
    """
    objects = list(dict.fromkeys(data.object))
    y = _labels(data, objects)
    folds = trial_folds(data.trial, params.folds)
    n_extra = params.augment_trials if augment_train else 0
    jobs, train_sets, test_sets = [], [], []
    for f, m in product(range(len(folds)), modalities):
        test = np.isin(data.trial, folds[f])
        rng = np.random.default_rng(stable_seed("augment", params.seed, context, "recognition", f, m))
        train_sets.append(augment(data.X[m][~test], y[~test], n_extra, rng, ddof=params.augment_ddof))
        test_sets.append(data.X[m][test])
        jobs.append((f, m))
    seeds = [stable_seed("mlp", params.seed, context, "recognition", f, m) for f, m in jobs]
    preds = _fit_classifiers("mlp", train_sets, test_sets, seeds, params, device)
    records, fold_out = [], []
    for f in range(len(folds)):
        test = np.isin(data.trial, folds[f])
        items = [(m, p) for (ff, m), p in zip(jobs, preds) if ff == f]
        for m, p in items:
            acc = fuse.accuracy(y[test], p.classes[np.argmax(p.proba, axis=1)])
            records.append(
                {"fold": f, "modality": m, "accuracy": float(acc), "train_accuracy": float(p.train_accuracy)}
            )
        fused = _fused_accuracy([p for _, p in items], y[test])
        records.append({"fold": f, "modality": "fused", "accuracy": float(fused), "train_accuracy": None})
        fold_out.append(
            {
                "object": data.object[test],
                "trial": data.trial[test],
                "proba": {m: p.proba for m, p in items},
                "classes": items[0][1].classes,
                "train_accuracy": {m: p.train_accuracy for m, p in items},
            }
        )
    fused_accs = [r["accuracy"] for r in records if r["modality"] == "fused"]
    return {"objects": objects, "records": records, "accuracy": float(np.mean(fused_accs)), "folds": fold_out}


def fuse_contexts(per_context_folds: list[list[dict]], objects) -> dict:
    """All-behaviors fusion of one tool: fuse every context × modality classifier per fold."""
    n_folds = len(per_context_folds[0])
    records = []
    for f in range(n_folds):
        folds = [ctx[f] for ctx in per_context_folds]
        ref = folds[0]
        order = np.lexsort((ref["trial"], [objects.index(o) for o in ref["object"]]))
        probas, weights = [], []
        for fo in folds:
            idx = {(o, t): i for i, (o, t) in enumerate(zip(fo["object"], fo["trial"]))}
            sel = [idx[(ref["object"][i], ref["trial"][i])] for i in order]
            for m, proba in fo["proba"].items():
                probas.append(np.asarray(proba)[sel])
                weights.append(fo["train_accuracy"][m])
        y_true = np.array([objects.index(ref["object"][i]) for i in order])
        y_hat = fuse.fused_predict(probas, weights, ref["classes"])
        records.append({"fold": f, "accuracy": float(fuse.accuracy(y_true, y_hat))})
    return {"records": records, "accuracy": float(np.mean([r["accuracy"] for r in records]))}

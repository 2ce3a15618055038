"""The classification of one projection (docs/protocol.md), from its latents.

``run_projection`` aligns (:func:`tooltransfer.evaluation.alignment.align_projection`), then
trains every classifier of every condition (baseline 1, baseline 2 and the transfer condition
of each method) on the same split, fuses the modalities by training accuracy and returns tidy
records. Nothing here reads or writes files.
"""

from __future__ import annotations

from itertools import product

import numpy as np

from ..vocabulary import projection_task
from . import classify, fuse
from .alignment import _methods, align_projection
from .latent import Latents
from .params import BASELINES, ProtocolParams
from .rows import Rows, _classifier_rows, classifier_sets, common_rows
from .splits import Split, stable_seed


def _fit_classifiers(kind, train_sets, test_sets, seeds, params, device):
    """``kind``'s classifiers; the scikit-learn ones other than the SVMs take the SVM's input
    standardisation (the harness fits every one of them on the raw rows)."""
    if kind == "mlp":
        opts = dict(params.mlp, standardize=params.mlp_standardize)
    else:
        opts = dict(
            params.svm,
            **params.sklearn,
            standardize=params.svm_standardize,
            svm_train_accuracy=params.svm_train_accuracy,
        )
    return classify.fit_predict(kind, train_sets, test_sets, seeds, device=device, **opts)


def _fused_accuracy(preds, y_test, rule=fuse.DEFAULT_RULE):
    """Fused accuracy (by ``rule``) of one condition's per-modality predictions."""
    return fuse.fused_accuracy(
        [p.proba for p in preds], preds[0].classes, y_test, [p.train_accuracy for p in preds], rule
    )


def classify_projection(
    source_data,
    target_data,
    latents: Latents,
    *,
    classifiers,
    params: ProtocolParams,
    fusion=(fuse.DEFAULT_RULE,),
    log=None,
) -> dict:
    """Every classifier of every condition of one projection in one setting, from its latents.

    Baseline 1 and 2 train on the input-space rows of the features; the transfer condition of
    each method on its latent rows (every alignment row of the novel objects, or their real
    training trials: ``transfer_rows``). Per classifier, repeat and modality a record, and per
    classifier, repeat and condition one fused record per rule of ``fusion`` (modality
    ``fused`` for the default rule, ``fused:<rule>`` for the others). Returns the
    per-projection result dict.
    """
    log = log or (lambda msg: None)
    meta = latents.meta
    source, target, setting = meta["source"], meta["target"], meta["setting"]
    modalities, methods, objects = meta["modalities"], meta["methods"], meta["objects"]
    if list(common_rows(source_data, target_data)[0]) != list(objects):
        raise ValueError(f"latents of {source} -> {target}: their objects are not those of the features")
    splits = [Split.from_dict(sp) for sp in meta["splits"]]
    if params.transfer_rows not in ("alignment", "train_trials"):
        raise ValueError(f"protocol.transfer_rows: {params.transfer_rows!r} is neither alignment nor train_trials")
    bad = [r for r in fusion if r not in fuse.RULES]
    if bad or fuse.DEFAULT_RULE not in fusion:
        raise ValueError(f"fusion: {list(fusion)} must hold {fuse.DEFAULT_RULE!r} and only rules of {list(fuse.RULES)}")
    n_extra = meta["n_extra"]
    n_baseline = n_extra if params.augment_baselines else 0
    n_transfer = n_extra if params.augment_transfer else 0
    from_alignment = params.transfer_rows == "alignment"
    entries = list(product(range(len(splits)), modalities))
    sets = {(r, m): classifier_sets(source_data, target_data, splits[r], m, objects=objects) for r, m in entries}
    name = f"{source} -> {target} [{setting}]"

    def transfer_rows(method, r, m) -> Rows:
        """The latent rows of ``method`` that train its transfer classifier."""
        rows = Rows(*latents.train[method, r, m])
        if from_alignment:
            return rows
        # the real training trials of the novel objects (real rows are never AUGMENTED)
        return rows.take(np.isin(rows.trial, splits[r].for_modality(m).train_trials))

    # every condition of every (repeat, modality), trained together; a method's variants that
    # differ only in their test rows (KEMA's) share one classifier
    expand = {m.name: list(m.conditions(params)) for m in _methods(methods, params)}
    trained = list(BASELINES) + list(methods)
    conditions = list(BASELINES) + [c for m in methods for c in expand[m]]
    jobs, train_sets, test_sets, y_tests, composition = [], [], [], [], {}
    for (r, m), cond in product(entries, trained):
        st = sets[r, m]
        if cond in BASELINES:
            train, n, spaces = st[cond], n_baseline, []
            tests = [(cond, st["target_test"].X)]
        else:
            train, n = transfer_rows(cond, r, m), n_transfer
            spaces = ["input"] if from_alignment and n_extra else []
            tests = [(c, latents.test[c, r, m]) for c in expand[cond]]
        rows = _classifier_rows(train, n, params, source, target, cond, r, m)
        spaces += ["latent" if cond not in BASELINES else "input"] if n else []
        jobs.append((r, m, cond, [c for c, _ in tests], [len(t) for _, t in tests]))
        train_sets.append((rows.X, rows.y))
        test_sets.append(np.concatenate([t for _, t in tests]))
        y_tests.append(st["target_test"].y)
        if m == modalities[0]:
            for c, _ in tests:
                composition.setdefault(r, {})[c] = rows.composition(objects, spaces)

    records = []
    for kind_ in classifiers:
        log(f"{name}: {len(jobs)} {kind_.upper()} classifiers")
        seeds = [stable_seed(kind_, params.seed, source, target, r, m, c) for r, m, c, _, _ in jobs]
        preds = _fit_classifiers(kind_, train_sets, test_sets, seeds, params, params.tl.get("device", "auto"))
        by_key = {}
        for (r, m, _, conds, sizes), pred, y_test in zip(jobs, preds, y_tests):
            for cond, part in zip(conds, np.split(pred.proba, np.cumsum(sizes)[:-1])):
                p = classify.Prediction(pred.classes, part, pred.train_accuracy)
                acc = fuse.accuracy(y_test, p.predict())
                records.append(_record(r, kind_, cond, m, acc, pred.train_accuracy))
                by_key.setdefault((r, cond), []).append(p)
        for rule in fusion:
            for (r, cond), items in by_key.items():
                y_test = _fused_labels(sets, r, modalities)
                records.append(
                    _record(r, kind_, cond, fuse.fused_modality(rule), _fused_accuracy(items, y_test, rule), None)
                    | {"fusion": rule}
                )

    rows_used = []
    for r in range(len(splits)):
        aligned = meta["alignment_rows"][r]
        rows_used.append(
            {
                **aligned,
                "test": sets[r, modalities[0]]["target_test"].composition(objects),
                "train": composition.get(r, {}),
            }
        )
    return {
        "source": source,
        "target": target,
        "setting": setting,
        "task": projection_task(source, target),
        "modalities": list(modalities),
        "classifiers": list(classifiers),
        "conditions": conditions,
        "objects": objects,
        "splits": meta["splits"],
        "records": records,
        "protocol": params.decisions() | {"object_splits_used": meta["object_splits_used"]},
        "rows": rows_used,
        "fusion": list(fusion),
        "n_shared": meta["n_shared"],
    }


def run_projection(
    source_data,
    target_data,
    *,
    source,
    target,
    setting,
    modalities,
    methods,
    classifiers,
    params: ProtocolParams,
    fusion=(fuse.DEFAULT_RULE,),
    log=None,
) -> dict:
    """All repeats of one projection in one setting: :func:`align_projection`, then
    :func:`classify_projection`; returns the per-projection result dict."""
    latents = align_projection(
        source_data,
        target_data,
        source=source,
        target=target,
        setting=setting,
        modalities=modalities,
        methods=methods,
        params=params,
        log=log,
    )
    return classify_projection(
        source_data, target_data, latents, classifiers=classifiers, params=params, fusion=fusion, log=log
    )


def _fused_labels(sets, r, modalities) -> np.ndarray:
    """The test labels of repeat ``r``, the same row for row in every modality (with a fold per
    modality the rows are other trials of the same objects, in the same order, as the harness fuses them)."""
    y = sets[r, modalities[0]]["target_test"].y
    for m in modalities[1:]:
        if not np.array_equal(sets[r, m]["target_test"].y, y):
            raise ValueError(f"repeat {r}: the {m} test rows are not those of {modalities[0]} object for object")
    return y


def _record(repeat, classifier, condition, modality, accuracy, train_accuracy):
    return {
        "repeat": int(repeat),
        "classifier": classifier,
        "condition": condition,
        "modality": modality,
        "accuracy": float(accuracy),
        "train_accuracy": None if train_accuracy is None else float(train_accuracy),
    }

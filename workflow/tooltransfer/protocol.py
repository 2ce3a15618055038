"""The evaluation protocol (protocol.md): one projection's repeats, and Table I recognition.

``run_projection`` trains, for every repeat and modality, the TL encoders (all of them in one
stacked model) and KEMA, then every classifier of every condition (baseline 1, baseline 2 and
the transfer condition of each method) on the same split, fuses the modalities by training
accuracy and returns tidy records. Nothing here reads or writes files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product

import numpy as np

from . import classify, fuse, kema, triplet
from .augment import augment
from .layout import projection_task
from .splits import projection_splits, stable_seed, trial_folds

BASELINES = ("baseline1", "baseline2")


@dataclass
class ProtocolParams:
    """Every knob of the protocol, with protocol.md's defaults."""

    repeats: int = 10
    seed: int = 0
    shared_objects: int = 10
    folds: int = 5
    augment_trials: int = 10
    augment_ddof: int = 0
    tl: dict = field(default_factory=dict)
    kema: dict = field(default_factory=dict)
    mlp: dict = field(default_factory=dict)
    svm: dict = field(default_factory=dict)

    @classmethod
    def from_config(cls, config: dict) -> "ProtocolParams":
        """Protocol parameters from the workflow's (validated) config, or the part of it a step uses."""
        p = config["protocol"]
        tl = dict(config.get("tl", {}))
        if "hidden" in tl:
            tl["hidden"] = tuple(tl["hidden"])
        return cls(
            repeats=p["repeats"],
            seed=p["seed"],
            shared_objects=p["shared_objects"],
            folds=p["folds"],
            augment_trials=p["augment_trials"],
            augment_ddof=p["augment_ddof"],
            tl=tl,
            kema=dict(config.get("kema", {})),
            mlp={f"mlp_{k}": v for k, v in config.get("mlp", {}).items()},
            svm={f"svm_{k}": v for k, v in config.get("svm", {}).items()},
        )


def common_rows(source, target):
    """Objects and trials present in both contexts (in layout order)."""
    objects = [o for o in dict.fromkeys(source.object) if o in set(target.object)]
    trials = sorted(set(source.trial.tolist()) & set(target.trial.tolist()))
    return objects, trials


def _mask(data, objects, trials):
    return np.isin(data.object, list(objects)) & np.isin(data.trial, list(trials))


def _labels(data, objects):
    index = {o: i for i, o in enumerate(objects)}
    return np.array([index.get(o, -1) for o in data.object])


def _fit_classifiers(kind, train_sets, test_sets, seeds, params, device):
    opts = params.mlp if kind == "mlp" else params.svm
    return classify.fit_predict(kind, train_sets, test_sets, seeds, device=device, **opts)


def _fused_accuracy(preds, y_test):
    """Fused accuracy of one condition's per-modality predictions."""
    probas = [p.proba for p in preds]
    weights = [p.train_accuracy for p in preds]
    y_hat = fuse.fused_predict(probas, weights, preds[0].classes)
    return fuse.accuracy(y_test, y_hat)


def run_projection(source_data, target_data, *, source, target, setting, modalities, methods,
                   classifiers, params: ProtocolParams, log=None) -> dict:
    """All repeats of one projection in one setting; returns the per-projection result dict."""
    log = log or (lambda msg: None)
    objects, trials = common_rows(source_data, target_data)
    splits = projection_splits(
        source, target, objects, trials, repeats=params.repeats,
        n_shared=params.shared_objects, n_folds=params.folds, seed=params.seed,
    )
    aug = setting == "aug"
    n_extra = params.augment_trials if aug else 0
    ys, yt = _labels(source_data, objects), _labels(target_data, objects)
    keep_s, keep_t = _mask(source_data, objects, trials), _mask(target_data, objects, trials)

    def extra(X, y, *key):
        rng = np.random.default_rng(stable_seed("augment", params.seed, source, target, *key))
        return augment(X, y, n_extra, rng, ddof=params.augment_ddof)

    # ---- alignment data and classifier rows, per (repeat, modality)
    entries = list(product(range(len(splits)), modalities))
    align, rows = {}, {}
    for r, m in entries:
        sp = splits[r]
        shared = np.isin(target_data.object, sp.shared) & keep_t
        Xs, Xt = source_data.X[m], target_data.X[m]
        align[r, m] = (
            extra(Xs[keep_s], ys[keep_s], "align-source", r, m),
            extra(Xt[shared], yt[shared], "align-target", r, m),
        )
        rows[r, m] = {
            "src_train": np.isin(source_data.object, sp.novel) & np.isin(source_data.trial, sp.train_trials),
            "tgt_train": np.isin(target_data.object, sp.novel) & np.isin(target_data.trial, sp.train_trials),
            "tgt_test": np.isin(target_data.object, sp.novel) & np.isin(target_data.trial, sp.test_trials),
        }

    name = f"{source} -> {target} [{setting}]"
    for r, sp in enumerate(splits):
        log(f"{name} repeat {r + 1}/{len(splits)}: shared {len(sp.shared)} objects, novel {', '.join(sp.novel)}; "
            f"test trials {', '.join(map(str, sp.test_trials))}")

    # ---- the methods: latent training and test features per (method, repeat, modality)
    latent = {}
    if "tl" in methods:
        epochs = params.tl.get("epochs", "?")
        log(f"{name}: training {len(entries)} TL encoders together "
            f"({len(splits)} repeats x {len(modalities)} modalities, {epochs} epochs)")
        enc = triplet.fit_triplet_encoders(
            [align[e][0][0] for e in entries], [align[e][0][1] for e in entries],
            [align[e][1][0] for e in entries], [align[e][1][1] for e in entries],
            [stable_seed("tl", params.seed, source, target, r, m) for r, m in entries],
            progress=lambda epoch, losses: log(_tl_progress(name, epoch, epochs, losses, entries)),
            **params.tl,
        )
        log(f"{name}: TL trained on {enc.device} in {enc.dtype}, {enc.update} Adam update")
        log(f"{name}: TL {enc.early_exit_summary()}")
        for i, (r, m) in enumerate(entries):
            rw = rows[r, m]
            latent["tl", r, m] = (
                (enc.transform(i, source_data.X[m][rw["src_train"]], "source"), ys[rw["src_train"]]),
                enc.transform(i, target_data.X[m][rw["tgt_test"]], "target"),
            )
    if "kema" in methods:
        log(f"{source} -> {target} [{setting}]: {len(entries)} KEMA alignments")
        for r, m in entries:
            (X1, y1), (X2, y2) = align[r, m]
            rw = rows[r, m]
            novel_t = np.isin(target_data.object, splits[r].novel) & keep_t
            Z1, _, Z2t = kema.kema(
                X1, y1, X2, y2, target_data.X[m][novel_t],
                rng=stable_seed("kema", params.seed, source, target, r, m), **params.kema,
            )
            # the first rows of the alignment data are the original ones, in data order
            src_train = rw["src_train"][keep_s]
            test_in_novel = rw["tgt_test"][novel_t]
            latent["kema", r, m] = ((Z1[: keep_s.sum()][src_train], ys[rw["src_train"]]), Z2t[test_in_novel])

    # ---- classifiers: every condition of every (repeat, modality), trained together
    conditions = list(BASELINES) + list(methods)
    jobs, train_sets, test_sets, y_tests = [], [], [], []
    for (r, m), cond in product(entries, conditions):
        rw = rows[r, m]
        if cond == "baseline1":
            train = (target_data.X[m][rw["tgt_train"]], yt[rw["tgt_train"]])
            test = target_data.X[m][rw["tgt_test"]]
        elif cond == "baseline2":
            train = (source_data.X[m][rw["src_train"]], ys[rw["src_train"]])
            test = target_data.X[m][rw["tgt_test"]]
        else:
            train, test = latent[cond, r, m]
        jobs.append((r, m, cond))
        train_sets.append(extra(*train, "classifier", cond, r, m))
        test_sets.append(test)
        y_tests.append(yt[rw["tgt_test"]])

    records = []
    for kind in classifiers:
        log(f"{source} -> {target} [{setting}]: {len(jobs)} {kind.upper()} classifiers")
        seeds = [stable_seed(kind, params.seed, source, target, r, m, c) for r, m, c in jobs]
        preds = _fit_classifiers(kind, train_sets, test_sets, seeds, params, params.tl.get("device", "auto"))
        by_key = {}
        for (r, m, cond), pred, y_test in zip(jobs, preds, y_tests):
            acc = fuse.accuracy(y_test, pred.classes[np.argmax(pred.proba, axis=1)])
            records.append(_record(r, kind, cond, m, acc, pred.train_accuracy))
            by_key.setdefault((r, cond), []).append((pred, y_test))
        for (r, cond), items in by_key.items():
            acc = _fused_accuracy([p for p, _ in items], items[0][1])
            records.append(_record(r, kind, cond, "fused", acc, None))

    return {
        "source": source,
        "target": target,
        "setting": setting,
        "task": projection_task(source, target),
        "modalities": list(modalities),
        "classifiers": list(classifiers),
        "conditions": conditions,
        "objects": objects,
        "splits": [s.as_dict() for s in splits],
        "records": records,
    }


def _tl_progress(name, epoch, epochs, losses, entries) -> str:
    """One progress line of a projection's stacked TL training: the loss overall and per repeat."""
    losses = np.asarray(losses, dtype=np.float64)
    repeats = sorted({r for r, _ in entries})
    by_repeat = [float(np.mean([losses[i] for i, (r, _) in enumerate(entries) if r == rr])) for rr in repeats]
    return (f"{name} TL epoch {epoch}/{epochs}: mean loss {float(np.mean(losses)):.4f} "
            f"(min {float(np.min(losses)):.4f}, max {float(np.max(losses)):.4f}); by repeat "
            + " ".join(f"{rr + 1}:{v:.4f}" for rr, v in zip(repeats, by_repeat)))


def _record(repeat, classifier, condition, modality, accuracy, train_accuracy):
    return {
        "repeat": int(repeat),
        "classifier": classifier,
        "condition": condition,
        "modality": modality,
        "accuracy": float(accuracy),
        "train_accuracy": None if train_accuracy is None else float(train_accuracy),
    }


def illustrative_latents(source_data, target_data, *, source, target, modality,
                         params: ProtocolParams, setting="aug", log=None) -> dict:
    """TL latent features of every row of both contexts, trained as in repeat 0 (Fig. 2)."""
    log = log or (lambda msg: None)
    objects, trials = common_rows(source_data, target_data)
    sp = projection_splits(source, target, objects, trials, repeats=1, n_shared=params.shared_objects,
                           n_folds=params.folds, seed=params.seed)[0]
    n_extra = params.augment_trials if setting == "aug" else 0
    ys, yt = _labels(source_data, objects), _labels(target_data, objects)
    shared = np.isin(target_data.object, sp.shared)

    def extra(X, y, *key):
        rng = np.random.default_rng(stable_seed("augment", params.seed, source, target, *key))
        return augment(X, y, n_extra, rng, ddof=params.augment_ddof)

    (Xs, ys_a), (Xt, yt_a) = (
        extra(source_data.X[modality], ys, "align-source", 0, modality),
        extra(target_data.X[modality][shared], yt[shared], "align-target", 0, modality),
    )
    name = f"{source} -> {target} [{setting}, {modality}, illustrative]"
    epochs = params.tl.get("epochs", "?")
    log(f"{name}: training one TL encoder ({epochs} epochs)")
    enc = triplet.fit_triplet_encoders(
        [Xs], [ys_a], [Xt], [yt_a], [stable_seed("tl", params.seed, source, target, 0, modality)],
        progress=lambda epoch, losses: log(f"{name} TL epoch {epoch}/{epochs}: loss {float(np.mean(losses)):.4f}"),
        **params.tl,
    )
    return {
        "source": source,
        "target": target,
        "modality": modality,
        "shared": list(sp.shared),
        "source_X": source_data.X[modality],
        "source_object": source_data.object,
        "target_X": target_data.X[modality],
        "target_object": target_data.object,
        "latent_source": enc.transform(0, source_data.X[modality], "source"),
        "latent_target": enc.transform(0, target_data.X[modality], "target"),
    }


def recognize_context(data, *, modalities, params: ProtocolParams, context: str, augment_train=True,
                      device="auto") -> dict:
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
            records.append({"fold": f, "modality": m, "accuracy": float(acc), "train_accuracy": float(p.train_accuracy)})
        fused = _fused_accuracy([p for _, p in items], y[test])
        records.append({"fold": f, "modality": "fused", "accuracy": float(fused), "train_accuracy": None})
        fold_out.append({
            "object": data.object[test], "trial": data.trial[test],
            "proba": {m: p.proba for m, p in items}, "classes": items[0][1].classes,
            "train_accuracy": {m: p.train_accuracy for m, p in items},
        })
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

"""The evaluation protocol (docs/protocol.md): one projection's repeats, and Table I recognition.

``run_projection`` trains, for every repeat and modality, the TL encoders (all of them in one
stacked model) and KEMA, then every classifier of every condition (baseline 1, baseline 2 and
the transfer condition of each method) on the same split, fuses the modalities by training
accuracy and returns tidy records. Which rows enter each set is decided by the
:class:`ProtocolParams` (``protocol.variant`` and the keys it sets, :mod:`tooltransfer.variants`).
Nothing here reads or writes files.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import product

import numpy as np

from . import classify, fuse, triplet, variants
from .augment import augment
from .latent import Latents
from .splits import Split, object_splits_used, projection_splits, stable_seed, trial_folds
from .vocabulary import projection_task

BASELINES = ("baseline1", "baseline2")
AUGMENTED = -1  # the trial number recorded for an augmented row

# config (section, key) -> ProtocolParams field, for the decisions a variant sets
_DECISION_FIELDS = {
    ("protocol", "object_splits"): "object_splits",
    ("protocol", "trial_fold"): "trial_fold",
    ("protocol", "augment_source"): "augment_source",
    ("protocol", "transfer_rows"): "transfer_rows",
    ("protocol", "augment_baselines"): "augment_baselines",
    ("protocol", "augment_transfer"): "augment_transfer",
    ("mlp", "standardize"): "mlp_standardize",
    ("svm", "standardize"): "svm_standardize",
    ("svm", "train_accuracy"): "svm_train_accuracy",
    ("kema", "sigma_mean"): "kema_sigma_mean",
}


@dataclass
class ProtocolParams:
    """Every knob of the protocol; the defaults are the ``released`` variant's."""

    repeats: int = 10
    seed: int = 0
    shared_objects: int = 10
    folds: int = 5
    augment_trials: int = 10
    augment_ddof: int = 0
    variant: str = "released"
    #: released (the authors' ten folds, repeat r = fold r) | seeded (drawn per projection)
    object_splits: str = "released"
    #: per_modality (released: each modality of a repeat draws its own trial fold) | per_repeat
    trial_fold: str = "per_modality"
    #: source objects augmented in the alignment data: novel (released) | all
    augment_source: str = "novel"
    #: transfer classifier rows: alignment (every source row of the novel objects that entered
    #: the alignment, augmented ones included) | train_trials (their 8 training trials)
    transfer_rows: str = "alignment"
    #: augment the baselines' / the transfer classifier's training rows from their own rows
    augment_baselines: bool = False
    augment_transfer: bool = False
    mlp_standardize: bool = False
    svm_standardize: bool = False
    svm_train_accuracy: str = "proba"
    kema_sigma_mean: str = "pairs"
    kema_variants: tuple = ("faithful", "aligned")
    tl: dict = field(default_factory=dict)
    kema: dict = field(default_factory=dict)
    #: plug-in methods: name -> "FILE.py:OBJECT" or "MODULE:OBJECT"; options per method name
    plugins: dict = field(default_factory=dict)
    method_params: dict = field(default_factory=dict)
    mlp: dict = field(default_factory=dict)
    svm: dict = field(default_factory=dict)
    #: settings of the harness's other classifiers, as ``<section>_<key>`` (knn, dt, rf, ab, gn)
    sklearn: dict = field(default_factory=dict)

    @classmethod
    def for_variant(cls, variant: str, **kwargs) -> ProtocolParams:
        """Parameters with every decision of ``variant`` (keyword arguments override)."""
        chosen = variants.decisions(variant)
        decided = {f: chosen[f"{s}.{k}"] for (s, k), f in _DECISION_FIELDS.items()}
        return cls(**{"variant": variant, **decided, **kwargs})

    @classmethod
    def from_config(cls, config: dict) -> ProtocolParams:
        """Protocol parameters from the workflow's (validated) config, or the part of it a step uses.

        Decisions left null take the value of ``protocol.variant``.
        """
        config = variants.resolve(config)
        p = config["protocol"]
        tl = dict(config.get("tl", {}))
        if "hidden" in tl:
            tl["hidden"] = tuple(tl["hidden"])
        decided = {f: config[s][k] for (s, k), f in _DECISION_FIELDS.items()}
        kema_opts = {k: v for k, v in config.get("kema", {}).items() if k not in ("variants", "sigma_mean")}
        own = {"standardize", "train_accuracy"}
        return cls(
            repeats=p["repeats"],
            seed=p["seed"],
            shared_objects=p["shared_objects"],
            folds=p["folds"],
            augment_trials=p["augment_trials"],
            augment_ddof=p["augment_ddof"],
            variant=p["variant"],
            kema_variants=tuple(config.get("kema", {}).get("variants", ("faithful", "aligned"))),
            tl=tl,
            kema=kema_opts,
            plugins=dict(config.get("plugins") or {}),
            method_params={k: dict(v) for k, v in (config.get("method_params") or {}).items()},
            mlp={f"mlp_{k}": v for k, v in config.get("mlp", {}).items() if k not in own},
            svm={f"svm_{k}": v for k, v in config.get("svm", {}).items() if k not in own},
            sklearn={
                f"{sec}_{k}": v
                for sec in classify.SECTIONS
                if sec not in ("mlp", "svm")
                for k, v in config.get(sec, {}).items()
            },
            **decided,
        )

    def decisions(self) -> dict:
        """The variant and every decision, as recorded in a projection's result."""
        out = {"variant": self.variant}
        out.update({f"{s}.{k}": getattr(self, f) for (s, k), f in _DECISION_FIELDS.items()})
        out["kema.variants"] = list(self.kema_variants)
        return out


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


@dataclass
class Rows:
    """Rows of one set: features ``X``, object labels ``y`` and ``trial`` (AUGMENTED for a drawn row)."""

    X: np.ndarray
    y: np.ndarray
    trial: np.ndarray

    def take(self, mask) -> Rows:
        return Rows(self.X[mask], self.y[mask], self.trial[mask])

    def augmented(self, n_extra, rng, ddof, labels=None) -> Rows:
        """These rows followed by ``n_extra`` drawn rows per label (of ``labels``)."""
        X, y = augment(self.X, self.y, n_extra, rng, ddof=ddof, labels=labels)
        return Rows(X, y, np.concatenate([self.trial, np.full(len(y) - len(self.y), AUGMENTED)]))

    def composition(self, objects, spaces=()) -> dict:
        """Per object: its real trials and how many drawn rows; where they were drawn (input
        space before the alignment, latent space after it). For the result file."""
        out = {}
        for i in np.unique(self.y):
            t = self.trial[self.y == i]
            out[objects[int(i)]] = {
                "trials": sorted(int(v) for v in t if v != AUGMENTED),
                "augmented": int(np.sum(t == AUGMENTED)),
            }
        return {"augmented_in": list(spaces), "objects": out}


def alignment_sets(
    source_data,
    target_data,
    split,
    modality,
    *,
    objects,
    trials,
    setting,
    source,
    target,
    params: ProtocolParams,
    repeat: int,
) -> dict:
    """The alignment data of one repeat and modality (input space).

    ``align_source``: every source row of the run's objects and trials; ``align_target``: the
    target's rows of ``split.shared``; both augmented in "aug" as the params say (each draw
    seeded by seed, projection, set, repeat and modality). ``target_novel``: the target's rows of
    the novel objects (KEMA projects them).
    """
    n_align = params.augment_trials if setting == "aug" else 0
    ys, yt = _labels(source_data, objects), _labels(target_data, objects)
    keep_s, keep_t = _mask(source_data, objects, trials), _mask(target_data, objects, trials)

    def rng(*key):
        return np.random.default_rng(stable_seed("augment", params.seed, source, target, *key))

    src_labels = [objects.index(o) for o in split.novel] if params.augment_source == "novel" else None
    shared_t = np.isin(target_data.object, split.shared) & keep_t
    novel_t = np.isin(target_data.object, split.novel)
    return {
        "align_source": _rows(source_data, ys, keep_s, modality).augmented(
            n_align, rng("align-source", repeat, modality), params.augment_ddof, labels=src_labels
        ),
        "align_target": _rows(target_data, yt, shared_t, modality).augmented(
            n_align, rng("align-target", repeat, modality), params.augment_ddof
        ),
        "target_novel": _rows(target_data, yt, novel_t & keep_t, modality),
    }


def classifier_sets(source_data, target_data, split, modality, *, objects) -> dict:
    """The input-space sets of one repeat and modality that the classifiers read.

    ``baseline1`` / ``baseline2``: the baselines' training rows (the novel objects' training
    trials in the target / the source); ``source_train``: the source's real training trials of
    the novel objects; ``target_test``: the target's novel objects' test trials. The trials are
    ``modality``'s fold (:meth:`Split.for_modality`).
    """
    split = split.for_modality(modality)
    ys, yt = _labels(source_data, objects), _labels(target_data, objects)
    novel_s, novel_t = np.isin(source_data.object, split.novel), np.isin(target_data.object, split.novel)
    train_s, train_t = np.isin(source_data.trial, split.train_trials), np.isin(target_data.trial, split.train_trials)
    test_t = np.isin(target_data.trial, split.test_trials)
    return {
        "source_train": _rows(source_data, ys, novel_s & train_s, modality),
        "baseline1": _rows(target_data, yt, novel_t & train_t, modality),
        "baseline2": _rows(source_data, ys, novel_s & train_s, modality),
        "target_test": _rows(target_data, yt, novel_t & test_t, modality),
    }


def repeat_sets(
    source_data,
    target_data,
    split,
    modality,
    *,
    objects,
    trials,
    setting,
    source,
    target,
    params: ProtocolParams,
    repeat: int,
) -> dict:
    """Every input-space set of one repeat and modality: :func:`alignment_sets` and
    :func:`classifier_sets` together."""
    return alignment_sets(
        source_data,
        target_data,
        split,
        modality,
        objects=objects,
        trials=trials,
        setting=setting,
        source=source,
        target=target,
        params=params,
        repeat=repeat,
    ) | classifier_sets(source_data, target_data, split, modality, objects=objects)


def _rows(data, y, mask, modality) -> Rows:
    return Rows(np.asarray(data.X[modality], dtype=np.float64)[mask], y[mask], np.asarray(data.trial)[mask])


def _classifier_rows(train: Rows, n_extra, params, source, target, cond, r, m) -> Rows:
    """A classifier's training rows, augmented from themselves when ``n_extra`` (seeded per set)."""
    rng = np.random.default_rng(stable_seed("augment", params.seed, source, target, "classifier", cond, r, m))
    return train.augmented(n_extra, rng, params.augment_ddof)


def projection_split_plan(
    source_data, target_data, *, source, target, params: ProtocolParams, modalities, repeats=None, log=None
):
    """Objects and trials common to both contexts, the splits of the projection's repeats and
    the kind of object split used (released folds fall back to seeded ones, logged, where
    they cannot apply); with ``protocol.trial_fold: per_modality`` a fold per repeat and one of
    ``modalities``."""
    repeats = params.repeats if repeats is None else repeats
    objects, trials = common_rows(source_data, target_data)
    kind, why = object_splits_used(params.object_splits, objects, params.shared_objects, repeats)
    if why and log:
        log(f"{source} -> {target}: {why}")
    splits = projection_splits(
        source,
        target,
        objects,
        trials,
        repeats=repeats,
        n_shared=params.shared_objects,
        n_folds=params.folds,
        seed=params.seed,
        object_splits=kind,
        trial_fold=params.trial_fold,
        modalities=tuple(modalities),
    )
    return objects, trials, splits, kind


def align_projection(
    source_data,
    target_data,
    *,
    source,
    target,
    setting,
    modalities,
    methods,
    params: ProtocolParams,
    n_shared: int | None = None,
    log=None,
) -> Latents:
    """The alignment of every repeat and modality of one projection in one setting.

    Aligns by each of ``methods`` (TL trains its encoders in one stacked model) and returns
    what the classifiers need (:class:`tooltransfer.latent.Latents`): per method, repeat and
    modality, the projection of every alignment row of the source's novel objects (augmented
    ones included, trial ``AUGMENTED``) and the projection of the target's test rows, per
    condition of the method (KEMA's faithful and sign-aligned variants both). ``n_shared``: the target's alignment data hold
    only the first ``n_shared`` of each repeat's shared objects (the shared-object curve).
    """
    log = log or (lambda msg: None)
    objects, trials, splits, kind = projection_split_plan(
        source_data, target_data, source=source, target=target, params=params, modalities=modalities, log=log
    )
    if n_shared is not None:
        if not 0 < n_shared <= params.shared_objects:
            raise ValueError(
                f"n_shared: {n_shared} is not between 1 and protocol.shared_objects = {params.shared_objects}"
            )
        splits = [replace(sp, shared=tuple(sp.shared[:n_shared])) for sp in splits]
    entries = list(product(range(len(splits)), modalities))
    novel_ids = [[objects.index(o) for o in sp.novel] for sp in splits]
    sets = {
        (r, m): alignment_sets(
            source_data,
            target_data,
            splits[r],
            m,
            objects=objects,
            trials=trials,
            setting=setting,
            source=source,
            target=target,
            params=params,
            repeat=r,
        )
        | classifier_sets(source_data, target_data, splits[r], m, objects=objects)
        for r, m in entries
    }
    name = f"{source} -> {target} [{setting}]"
    log_splits(name, splits, log)

    out = Latents({})
    runs = [
        method_latents(
            out, method, sets, novel_ids, splits, source=source, target=target, name=name, params=params, log=log
        )
        for method in _methods(methods, params)
    ]
    first = modalities[0]
    drawn = ["input"] if setting == "aug" and params.augment_trials else []
    out.meta = latent_meta(source, target, setting, modalities, methods, objects, trials, splits, kind, params)
    # where and how the methods computed (TL: device, precision), from the first that says
    out.meta["run"] = next((r for r in runs if r is not None), None)
    out.meta["alignment_rows"] = [
        {
            "alignment_source": sets[r, first]["align_source"].composition(objects, drawn),
            "alignment_target": sets[r, first]["align_target"].composition(objects, drawn),
        }
        for r in range(len(splits))
    ]
    return out


def log_splits(name, splits, log) -> None:
    """One log line per repeat: where its objects come from, its novel objects, its test trials
    (each modality's, where it draws its own)."""
    for r, sp in enumerate(splits):
        where = f"released fold {sp.object_fold}" if sp.object_fold is not None else "seeded"
        if sp.modality_folds:
            tests = "; ".join(f"{m} test trials {', '.join(map(str, te))}" for m, _, te in sp.modality_folds)
        else:
            tests = f"test trials {', '.join(map(str, sp.test_trials))}"
        log(
            f"{name} repeat {r + 1}/{len(splits)}: objects {where}, shared {len(sp.shared)}, novel {', '.join(sp.novel)}; {tests}"
        )


def latent_meta(source, target, setting, modalities, methods, objects, trials, splits, kind, params) -> dict:
    """What a latent file records of its alignment besides the rows (the splits, the objects, …)."""
    return {
        "source": source,
        "target": target,
        "setting": setting,
        "modalities": list(modalities),
        "methods": list(methods),
        "objects": objects,
        "trials": [int(t) for t in trials],
        "splits": [sp.as_dict() for sp in splits],
        "object_splits_used": kind,
        "n_shared": int(len(splits[0].shared)) if splits else params.shared_objects,
        "n_extra": params.augment_trials if setting == "aug" else 0,
    }


def _methods(methods, params: ProtocolParams) -> list:
    """The method objects of ``methods`` (names of shipped methods or of ``params.plugins``)."""
    from . import methods as registry

    return registry.resolve(methods, params.plugins, params)


def method_latents(out: Latents, method, sets: dict, novel_ids, splits, *, source, target, name, params, log):
    """Align every ``(repeat, modality)`` of ``sets`` by ``method`` and put its latent rows into
    ``out``: the projection of the source's novel-object alignment rows (``novel_ids[repeat]``)
    and of the target's test rows, per condition. Seeds derive from the method's name,
    ``source`` and ``target`` (a multi-source group passes its id as ``source``). Returns the
    method's record of where and how it computed (TL's arithmetic), or None."""
    from .methods import Problem

    problems = []
    for r, m in sets:
        st = sets[r, m]
        a, novel_t = st["align_source"], st["target_novel"]
        problems.append(
            Problem(
                key=(r, m),
                align_source=a,
                align_target=st["align_target"],
                source_novel=np.isin(a.y, novel_ids[r]),
                target_test=st["target_test"],
                target_novel=novel_t,
                test_mask=np.isin(novel_t.trial, splits[r].for_modality(m).test_trials),
                seed=stable_seed(method.name, params.seed, source, target, r, m),
            )
        )
    options = {**getattr(method, "defaults", {}), **params.method_params.get(method.name, {})}
    context = {"source": source, "target": target, "name": name}
    answers, record = method.align(problems, params=params, options=options, context=context, log=log)
    for p in problems:
        got = answers[p.key]
        a = p.align_source
        out.train[method.name, *p.key] = (got.train, a.y[p.source_novel], a.trial[p.source_novel])
        for cond, X in got.test.items():
            out.test[cond, *p.key] = X
    return record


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


def illustrative_latents(
    source_data, target_data, *, source, target, modality, params: ProtocolParams, setting="aug", log=None
) -> dict:
    """TL latent features of every row of both contexts, trained as in repeat 0 (Fig. 2)."""
    log = log or (lambda msg: None)
    objects, trials = common_rows(source_data, target_data)
    kind, _ = object_splits_used(params.object_splits, objects, params.shared_objects, params.repeats)
    sp = projection_splits(
        source,
        target,
        objects,
        trials,
        repeats=1,
        n_shared=params.shared_objects,
        n_folds=params.folds,
        seed=params.seed,
        object_splits=kind,
        trial_fold=params.trial_fold,
        modalities=(modality,),
    )[0]
    st = repeat_sets(
        source_data,
        target_data,
        sp,
        modality,
        objects=objects,
        trials=trials,
        setting=setting,
        source=source,
        target=target,
        params=params,
        repeat=0,
    )
    (Xs, ys_a), (Xt, yt_a) = (st["align_source"].X, st["align_source"].y), (st["align_target"].X, st["align_target"].y)
    name = f"{source} -> {target} [{setting}, {modality}, illustrative]"
    epochs = params.tl.get("epochs", "?")
    log(f"{name}: training one TL encoder ({epochs} epochs)")
    enc = triplet.fit_triplet_encoders(
        [Xs],
        [ys_a],
        [Xt],
        [yt_a],
        [stable_seed("tl", params.seed, source, target, 0, modality)],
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
        "tl_run": enc.arithmetic(),
    }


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

"""The alignment of one projection (docs/protocol.md): its splits, and every repeat and modality
aligned by each method (TL trains its encoders in one stacked model) into the latent rows the
classifiers read (:class:`tooltransfer.evaluation.latent.Latents`); Fig. 2's illustrative TL
latents. Nothing here reads or writes files.
"""

from __future__ import annotations

from dataclasses import replace
from itertools import product

import numpy as np

from .latent import Latents
from .params import ProtocolParams
from .rows import alignment_sets, classifier_sets, common_rows, repeat_sets
from .splits import object_splits_used, projection_splits, stable_seed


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
    what the classifiers need (:class:`tooltransfer.evaluation.latent.Latents`): per method, repeat and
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
    from .. import methods as registry

    return registry.resolve(methods, params.plugins, params)


def method_latents(out: Latents, method, sets: dict, novel_ids, splits, *, source, target, name, params, log):
    """Align every ``(repeat, modality)`` of ``sets`` by ``method`` and put its latent rows into
    ``out``: the projection of the source's novel-object alignment rows (``novel_ids[repeat]``)
    and of the target's test rows, per condition. Seeds derive from the method's name,
    ``source`` and ``target`` (a multi-source group passes its id as ``source``). Returns the
    method's record of where and how it computed (TL's arithmetic), or None."""
    from ..methods import Problem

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
    from ..methods import triplet  # torch: only the illustrative latents train here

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

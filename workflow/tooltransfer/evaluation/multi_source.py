"""Multi-source transfer: a target context learns from several source contexts at once.

Beyond the paper and the authors' harness (docs/multi_source.md). A *group* is a target and
its sources; its id is the sources' ids joined by ``+`` (a group of one source has that
source's id, so every seed, split and row is the single-source projection's). TL only: the
released KEMA aligns two domains.

The alignment is the two-context TL with every source's alignment rows stacked on the source
side: anchors are the rows of every source, positives and negatives are drawn from the rows
of every source and of the target's shared objects, by object label
(:func:`tooltransfer.methods.triplet.draw_triplets`). Each source's rows are augmented from that
source's own rows, with the seeds of its single-source projection; the target's with the
group's. The transfer classifier trains on the projected novel-object rows of every source
(:func:`tooltransfer.evaluation.classification.classify_projection` reads the group's latents unchanged, with
the sources' feature rows pooled for baseline 2).
"""

from __future__ import annotations

from itertools import product

import numpy as np

from ..io.store import ContextData
from ..methods import BUILTIN
from ..vocabulary import group_id
from .alignment import latent_meta, log_splits, method_latents, projection_split_plan
from .latent import Latents
from .params import ProtocolParams
from .rows import Rows, alignment_sets, classifier_sets

#: the alignment methods that extend to several sources
METHODS = ("tl",)


def group_rows(source_datas, target_data) -> tuple[list, list]:
    """Objects (in the first source's order) and trials present in every source and the target."""
    others = [set(d.object) for d in (*source_datas[1:], target_data)]
    objects = [o for o in dict.fromkeys(source_datas[0].object) if all(o in s for s in others)]
    trials = set(target_data.trial.tolist())
    for d in source_datas:
        trials &= set(d.trial.tolist())
    return objects, sorted(trials)


def pool_contexts(datas, objects, trials, names=None) -> ContextData:
    """The rows of ``objects`` x ``trials`` of every context of ``datas``, stacked in that order
    (the modalities all of them hold; a modality must have one width in all)."""
    names = names or [f"context {i}" for i in range(len(datas))]
    keep = [np.isin(d.object, list(objects)) & np.isin(d.trial, list(trials)) for d in datas]
    mods = [m for m in datas[0].X if all(m in d.X for d in datas)]
    for m in mods:
        widths = {n: d.X[m].shape[1] for n, d in zip(names, datas)}
        if len(set(widths.values())) > 1:
            raise ValueError(f"modality {m}: feature widths differ between contexts ({widths})")
    return ContextData(
        {m: np.vstack([d.X[m][k] for d, k in zip(datas, keep)]) for m in mods},
        np.concatenate([d.object[k] for d, k in zip(datas, keep)]),
        np.concatenate([d.trial[k] for d, k in zip(datas, keep)]),
    )


def _stack(rows) -> Rows:
    return Rows(
        np.vstack([r.X for r in rows]), np.concatenate([r.y for r in rows]), np.concatenate([r.trial for r in rows])
    )


def align_group(
    source_datas,
    target_data,
    *,
    sources,
    target,
    setting,
    modalities,
    params: ProtocolParams,
    log=None,
) -> Latents:
    """The TL alignment of one group in one setting, as :class:`tooltransfer.evaluation.latent.Latents`.

    Per repeat and modality: one encoder for every source and the target (config ``tl``), its
    projection of every source's novel-object alignment rows (stacked in source order) and of
    the target's test rows. Splits are the projection's for a group of one source; otherwise
    drawn with the group's id (released object folds are the same for every group).
    """
    log = log or (lambda msg: None)
    sources = list(sources)
    if len(sources) != len(source_datas) or not sources:
        raise ValueError(f"sources: {len(sources)} names for {len(source_datas)} source contexts")
    gid = group_id(sources)
    objects, trials = group_rows(source_datas, target_data)
    own = [pool_contexts([d], objects, trials) for d in source_datas]
    pooled = pool_contexts(own, objects, trials, names=sources)
    objects, trials, splits, kind = projection_split_plan(
        pooled, target_data, source=gid, target=target, params=params, modalities=modalities, log=log
    )
    entries = list(product(range(len(splits)), modalities))
    novel_ids = [[objects.index(o) for o in sp.novel] for sp in splits]
    common = dict(objects=objects, trials=trials, setting=setting, target=target, params=params)
    sets, per_source = {}, {}
    for r, m in entries:
        st = alignment_sets(pooled, target_data, splits[r], m, source=gid, repeat=r, **common)
        per_source[r, m] = [
            alignment_sets(d, target_data, splits[r], m, source=s, repeat=r, **common)["align_source"]
            for s, d in zip(sources, own)
        ]
        st["align_source"] = _stack(per_source[r, m])
        sets[r, m] = st | classifier_sets(pooled, target_data, splits[r], m, objects=objects)
    name = f"{gid} -> {target} [{setting}, {len(sources)} sources]"
    log_splits(name, splits, log)
    out = Latents({})
    tl_run = method_latents(
        out, BUILTIN["tl"], sets, novel_ids, splits, source=gid, target=target, name=name, params=params, log=log
    )
    drawn = ["input"] if setting == "aug" and params.augment_trials else []
    first = modalities[0]
    out.meta = latent_meta(gid, target, setting, modalities, METHODS, objects, trials, splits, kind, params)
    out.meta["sources"] = sources
    out.meta["run"] = tl_run
    out.meta["alignment_rows"] = [
        {
            "alignment_sources": {
                s: rows.composition(objects, drawn) for s, rows in zip(sources, per_source[r, first])
            },
            "alignment_target": sets[r, first]["align_target"].composition(objects, drawn),
        }
        for r in range(len(splits))
    ]
    return out

"""Steps of workflow/rules/multi_source.smk: a multi-source group's alignment and classification,
and the multi-source table."""

from __future__ import annotations

import time

from ..io.results import write_npz
from ..threads import limited_threads
from ..vocabulary import group_id
from .common import _aligned_config, _logging, _provenance_line, _record_arithmetic, _tapped, load_features
from .transfer import _classify_latents


def _load_group(source_features, target_features):
    """The sources' and the target's features, and the sources pooled over their common rows."""
    from ..evaluation.multi_source import group_rows, pool_contexts

    srcs, tgt = [load_features(p) for p in source_features], load_features(target_features)
    return srcs, tgt, pool_contexts(srcs, *group_rows(srcs, tgt), names=[str(p) for p in source_features])


def align_multi_source(
    *,
    source_features,
    target_features,
    sources,
    target,
    group,
    setting,
    config,
    modalities,
    latent,
    threads,
    log,
    log_every=None,
):
    """The TL latent rows of one multi-source group in one setting (:func:`tooltransfer.evaluation.multi_source.align_group`)."""
    from ..evaluation.multi_source import align_group
    from ..evaluation.params import ProtocolParams

    srcs, tgt, pooled = _load_group(source_features, target_features)
    mods = [m for m in modalities if m in pooled.X and m in tgt.X]
    t0 = time.perf_counter()
    with limited_threads(threads):
        latents = align_group(
            srcs,
            tgt,
            sources=sources,
            target=target,
            setting=setting,
            modalities=mods,
            params=ProtocolParams.from_config(_logging(config, log_every)),
            log=log.info,
        )
    latents.meta.update(group=group, config=_aligned_config(config))
    _record_arithmetic(latents.meta, threads)
    write_npz(latent, **latents.to_arrays())
    log.info(
        f"{group} group of {target} [{setting}]: {len(sources)} sources aligned in {time.perf_counter() - t0:.1f} s"
    )


def classify_multi_source(
    *,
    latent,
    source_features,
    target_features,
    sources,
    target,
    group,
    settings,
    config,
    modalities,
    dataset_source,
    results,
    threads,
    log,
):
    """Every classifier and condition of one multi-source group, one result file per setting
    (baseline 2 trains on every source's rows; see :func:`tooltransfer.steps.transfer.classify`)."""
    _, tgt, pooled = _load_group(source_features, target_features)
    extra = {"group": group, "sources": list(sources)}
    _classify_latents(
        pooled,
        tgt,
        latent=latent,
        transfer=results,
        source=group_id(sources),
        target=target,
        settings=settings,
        config=config,
        modalities=modalities,
        dataset_source=dataset_source,
        threads=threads,
        log=log,
        extra=extra,
    )


def make_multi_source_table(
    *, multi, single, multi_source_csv, multi_source_md, multi_source_tex, provenance, classifier, log
):
    """The multi-source table from the groups' result files and their sources' single-source ones."""
    from ..evaluation import fuse
    from ..reporting import tables

    entries = []
    table = tables.multi_source_table(
        tables.records_frame(_tapped(multi, entries), modalities=[fuse.FUSED], fields=("group",)),
        tables.records_frame(_tapped(single, entries), modalities=[fuse.FUSED]),
        classifier=classifier,
    )
    line = _provenance_line(provenance, entries)
    tables.write_table(
        table,
        csv=multi_source_csv,
        markdown=multi_source_md,
        latex=multi_source_tex,
        label="tab:multi_source",
        provenance=line,
    )
    log.info(f"multi-source table from {len(multi)} group files and {len(single)} single-source files ({line})")

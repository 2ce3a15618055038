"""One function per workflow step: read the step's inputs, call the library, write its outputs.

workflow/scripts/<rule>.py only unpack ``snakemake`` and call one of these, so every step can
also be run (and tested) without Snakemake.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from . import arithmetic, vocabulary
from .io.results import read_intermediate, read_npz, write_json, write_npz
from .threads import limited_threads


# ---------------------------------------------------------------- data sources
def simulate_tool(*, manifest, root, tool, behaviors, objects, trials, seed, length_scale, arithmetic_mode=None, log):
    """Write the simulated raw recordings of one tool, then the manifest of the files written;
    ``arithmetic_mode``: the run's (a rerun trigger: the simulator computes in it)."""
    from .io.atomic import write_text
    from .simulate import write_tool

    t0 = time.perf_counter()
    paths = write_tool(root, tool, behaviors, objects, range(trials), seed, length_scale)
    write_text(manifest, "path\tbytes\n" + "".join(f"{p}\t{Path(p).stat().st_size}\n" for p in paths))
    log.info(
        f"simulated ur5_{tool}: {len(behaviors)} behaviors x {len(objects)} objects x "
        f"{trials} trials in {time.perf_counter() - t0:.1f} s (length_scale {length_scale})"
    )


def download(*, dataset, url, sha256, log, deadline_s=None):
    """Fetch the dataset file to ``dataset``, verified against its sha256, abandoned after ``deadline_s``."""
    from .download import fetch

    log.info(f"downloading {url} -> {dataset}")
    fetch(url, sha256, Path(dataset), deadline=deadline_s)
    log.info("checksum verified")


def unpack_raw(*, archive, raw, max_members, max_bytes, log, max_ratio=None, sha256=None, fingerprint=None):
    """Unpack a .zip/.tar(.gz) of the raw layout into the folder ``raw``
    (:func:`tooltransfer.io.unpack.unpack_archive`: its ``ur5_<tool>`` folders found inside any
    single wrapping folder, archiver cruft left out, at most ``max_members`` members and
    ``max_bytes`` bytes, at most ``max_ratio`` times the archive's own size). ``sha256``: the archive's required checksum (a download), verified
    first; ``fingerprint``: its content's, as planning saw it (a rerun trigger only).
    """
    from .io.unpack import unpack_archive

    if sha256:
        from .download import verify

        verify(archive, sha256)
    unpack_archive(archive, raw, max_members=max_members, max_bytes=max_bytes, max_ratio=max_ratio)
    log.info(f"unpacked {archive} into {raw}")


# ---------------------------------------------------------------- features
def load_features(path):
    """One context's features file, refused if it records another arithmetic than this job's."""
    from .io.store import load_context

    data = load_context(path)
    arithmetic.check_made_in_this_arithmetic(data.meta, path)
    return data


def featurize(
    *,
    raw,
    features,
    root,
    tool,
    behavior,
    objects,
    modalities,
    recipe,
    min_seconds=0.0,
    arithmetic_mode=None,
    content=None,
    log,
):
    """Discretized features of one context from its raw recordings under ``root`` (none shorter than
    ``min_seconds``), written to ``features``. ``raw``: the context's files as the DAG sees them;
    ``arithmetic_mode``: the run's (a rerun trigger; the file records the arithmetic it was made in);
    ``content``: the recordings' content digest (a rerun trigger).

    Features with nothing to learn (a constant modality, one recording twice) are refused.
    """
    from .features import featurize_trials
    from .io.raw import scan_context
    from .io.store import save_context
    from .validate import check_features

    t0 = time.perf_counter()
    trials = scan_context(root, tool, behavior, objects)
    feats = featurize_trials(trials, modalities, recipe, min_seconds)
    check_features(feats["X"], feats["object"], feats["trial"], f"{Path(root) / f'ur5_{tool}'}/…/{behavior}")
    save_context(features, feats["X"], feats["object"], feats["trial"], meta=arithmetic.record())
    dims = {m: x.shape[1] for m, x in feats["X"].items()}
    log.info(f"{tool} {behavior}: {len(trials)} trials -> {dims} in {time.perf_counter() - t0:.1f} s")


def import_features(*, pickle, features, contexts, objects, modalities, folds, log, sha256=None, fingerprint=None):
    """Per-context feature files (``features``, one per context) from a released (or compatible)
    discretized pickle (copied, not computed: they record no arithmetic).

    The data are checked as planning checks a local pickle (a downloaded one is first seen here,
    and verified against its ``sha256``); ``fingerprint``: the pickle's content sha256 as
    planning saw it (a rerun trigger only).
    """
    from .io.store import load_discretized, save_context
    from .validate import check_data

    if sha256:
        from .download import verify

        verify(pickle, sha256)
    data = load_discretized(pickle)
    check_data(data, contexts, objects, modalities, [], folds, str(pickle))
    for context, out in zip(contexts, features):
        cd = data[vocabulary.split_context(context)]
        keep = np.isin(cd.object, objects)
        X = {m: cd.X[m][keep] for m in modalities if m in cd.X}
        save_context(out, X, cd.object[keep], cd.trial[keep])
        log.info(f"{context}: {int(keep.sum())} rows, {', '.join(f'{m} D={x.shape[1]}' for m, x in X.items())}")


# ---------------------------------------------------------------- recognition (Table I)
def recognize_context(*, features, json, folds, tool, behavior, config, modalities, dataset_source, threads, log):
    """Table I accuracy of one context; the folds' probabilities for the all-behaviors fusion."""
    from .device import select_device
    from .evaluation.params import ProtocolParams
    from .evaluation.recognition import recognize_context as recognize

    data = load_features(features)
    params = ProtocolParams.from_config(config)
    mods = [m for m in modalities if m in data.X]
    context = vocabulary.context_id(tool, behavior)
    t0 = time.perf_counter()
    with limited_threads(threads):
        res = recognize(
            data,
            modalities=mods,
            params=params,
            context=context,
            augment_train=config["recognition"]["augment"],
            device=config["tl"]["device"],
        )
    made = arithmetic.record(device=select_device(config["tl"]["device"]).type, threads=threads)
    write_npz(folds, **_folds_arrays(res["folds"], mods), meta=_meta_array(made))
    write_json(
        json,
        {
            "tool": tool,
            "behavior": behavior,
            "dataset_source": dataset_source,
            "modalities": mods,
            "objects": res["objects"],
            "records": res["records"],
            "accuracy": res["accuracy"],
            **made,
        },
    )
    log.info(
        f"{context}: fused accuracy {100 * res['accuracy']:.2f} % over {params.folds} folds "
        f"in {time.perf_counter() - t0:.1f} s"
    )


def _meta_array(meta) -> np.ndarray:
    """A JSON record as an npz entry (digests leave its ``machine`` and ``code`` out)."""
    return np.array(json.dumps(meta, sort_keys=True))


def _meta_from_array(arrays) -> dict:
    """The JSON record of an npz's ``meta`` entry ({} if it has none)."""
    return json.loads(str(arrays["meta"])) if "meta" in arrays else {}


def _folds_arrays(folds, modalities):
    out = {"modalities": np.array(modalities), "n_folds": np.array(len(folds))}
    for f, fo in enumerate(folds):
        out[f"f{f}_object"] = np.asarray(fo["object"]).astype(str)
        out[f"f{f}_trial"] = np.asarray(fo["trial"])
        out[f"f{f}_classes"] = np.asarray(fo["classes"])
        for m in modalities:
            out[f"f{f}_proba_{m}"] = fo["proba"][m]
            out[f"f{f}_train_accuracy_{m}"] = np.array(fo["train_accuracy"][m])
    return out


def _folds_from_arrays(arrays):
    mods = [str(m) for m in arrays["modalities"]]
    return [
        {
            "object": arrays[f"f{f}_object"],
            "trial": arrays[f"f{f}_trial"],
            "classes": arrays[f"f{f}_classes"],
            "proba": {m: arrays[f"f{f}_proba_{m}"] for m in mods},
            "train_accuracy": {m: float(arrays[f"f{f}_train_accuracy_{m}"]) for m in mods},
        }
        for f in range(int(arrays["n_folds"]))
    ]


def recognize_all_behaviors(*, folds, json, tool, objects, dataset_source, log):
    """All-behaviors fusion of one tool (Table I, bottom row) from its contexts' ``folds`` files."""
    from .evaluation.recognition import fuse_contexts

    arrays = [read_npz(p) for p in folds]
    per_context = [_folds_from_arrays(a) for a in arrays]
    made = {str(p): _meta_from_array(a) for p, a in zip(folds, arrays)}
    res = fuse_contexts(per_context, list(objects))
    own = arithmetic.record()
    write_json(
        json,
        {
            "tool": tool,
            "dataset_source": dataset_source,
            "n_contexts": len(per_context),
            "records": res["records"],
            "accuracy": res["accuracy"],
            # the contexts' arithmetic (one, or refused), this job's machine and code
            "arithmetic": arithmetic.common((p, m.get("arithmetic")) for p, m in made.items()),
            "machine": own["machine"],
            "code": own["code"],
        },
    )
    log.info(f"{tool}: all-behaviors fused accuracy {100 * res['accuracy']:.2f} %")


# ---------------------------------------------------------------- transfer
def _settings(settings, setting) -> list:
    """The settings of a transfer job: its ``settings`` param, or the one ``setting`` wildcard."""
    return list(settings) if settings is not None else [setting]


def _logging(config, log_every) -> dict:
    """``config`` with ``tl.log_every`` (the job's resource) where the rule gives it and TL aligns."""
    if log_every is None or "tl" not in config:
        return config
    return {**config, "tl": {**config["tl"], "log_every": int(log_every)}}


def _aligned_config(config) -> dict:
    """The config sections a latent file records of its alignment."""
    keys = ("protocol", "tl", "kema", "plugins", "plugin_sha256", "method_params")
    return {k: config[k] for k in keys if k in config}


def _record_arithmetic(meta: dict, threads) -> None:
    """Replace a latent file's ``run`` (where its method computed, where it says) by its arithmetic record."""
    run = meta.pop("run", None)
    meta["run_recorded"] = run is not None
    meta.update(arithmetic.record(**(run or {}), threads=threads))


def align(
    *,
    source_features,
    target_features,
    latent,
    source,
    target,
    config,
    modalities,
    threads,
    log,
    settings=None,
    setting=None,
    n_shared=None,
    log_every=None,
    method=None,
):
    """The latent rows of one projection by its methods (``config["methods"]``: the one
    ``method`` of the wildcard, or all of them), one npz per setting.

    ``latent``: the latent files, one per setting of ``settings`` (or of the one ``setting``, as
    the curve's wildcard gives it), each aligned on its own as if in a job of its own;
    ``source``/``target``: the contexts; ``config``: the alignment's part of the config
    (:func:`tooltransfer.plan.align_config`); ``n_shared``: align with only the first n shared
    objects of each repeat (the curve's wildcard); ``log_every``: ``tl.log_every``, a resource.
    """
    if n_shared is not None:
        n_shared = int(n_shared)
    from .evaluation.alignment import align_projection
    from .evaluation.params import ProtocolParams

    if method is not None and list(config["methods"]) != [method]:
        raise ValueError(f"config: the alignment of {method} reads the config of {config['methods']}")
    params = ProtocolParams.from_config(_logging(config, log_every))
    src, tgt = load_features(source_features), load_features(target_features)
    mods = [m for m in modalities if m in src.X and m in tgt.X]
    for setting_, latent_path in zip(_settings(settings, setting), latent, strict=True):
        t0 = time.perf_counter()
        with limited_threads(threads):
            latents = align_projection(
                src,
                tgt,
                source=source,
                target=target,
                setting=setting_,
                modalities=mods,
                methods=config["methods"],
                params=params,
                n_shared=n_shared,
                log=log.info,
            )
        latents.meta["config"] = _aligned_config(config)
        _record_arithmetic(latents.meta, threads)
        write_npz(latent_path, **latents.to_arrays())
        log.info(
            f"{source} -> {target} [{setting_}] aligned in {time.perf_counter() - t0:.1f} s: "
            f"{len(latents.train)} latent training sets, {len(latents.test)} latent test sets"
        )


def classify(
    *,
    latent,
    source_features,
    target_features,
    transfer,
    source,
    target,
    config,
    modalities,
    dataset_source,
    threads,
    log,
    settings=None,
    setting=None,
    n_shared=None,
):
    """Every classifier, condition and fusion rule of one projection, one result file per setting.

    ``latent`` / ``transfer``: the latent files and result files, one per setting of ``settings``
    (or of the one ``setting``, as the curve's wildcard gives it); ``config``: the
    classification's part of the config (:func:`tooltransfer.plan.classify_config`);
    ``n_shared``: the curve's count, only named in the log (the latents carry it).
    """

    src, tgt = load_features(source_features), load_features(target_features)
    _classify_latents(
        src,
        tgt,
        latent=latent,
        transfer=transfer,
        source=source,
        target=target,
        settings=_settings(settings, setting),
        config=config,
        modalities=modalities,
        dataset_source=dataset_source,
        threads=threads,
        log=log,
        note="" if n_shared is None else f", first {n_shared} shared objects",
    )


def _classify_latents(
    src,
    tgt,
    *,
    latent,
    transfer,
    source,
    target,
    settings,
    config,
    modalities,
    dataset_source,
    threads,
    log,
    note="",
    extra=None,
):
    """:func:`classify` of loaded features (``src``: one source context, or a group's sources
    pooled); ``note``: added to the log line; ``extra``: fields added to every result file."""
    from .evaluation.classification import classify_projection
    from .evaluation.classify import SECTIONS
    from .evaluation.latent import Latents, merge
    from .evaluation.params import ProtocolParams

    params = ProtocolParams.from_config(config)
    first = config["classifiers"][0]
    latent = [str(p) for p in latent]
    per, rest = divmod(len(latent), len(settings))
    if rest or not per:
        raise ValueError(f"latent: {len(latent)} files do not divide into the {len(settings)} settings {settings}")
    for i, (setting, output) in enumerate(zip(settings, transfer, strict=True)):
        paths = latent[i * per : (i + 1) * per]  # this setting's, one file per method (or one for all)
        parts = []
        for latent_path in paths:
            part = Latents.from_arrays(read_intermediate(latent_path), where=latent_path)
            meta = part.meta
            if (meta["source"], meta["target"], meta["setting"]) != (source, target, setting):
                raise ValueError(
                    f"{latent_path}: latents of {meta['source']} -> {meta['target']} [{meta['setting']}], "
                    f"not of {source} -> {target} [{setting}]"
                )
            missing = [m for m in meta["modalities"] if m not in modalities]
            if missing:
                raise ValueError(f"{latent_path}: modality {missing[0]} is not one of the run's {list(modalities)}")
            parts.append(part)
        latents = merge(parts, paths)
        meta = latents.meta
        _check_methods_aligned(meta, config, paths)
        t0 = time.perf_counter()
        with limited_threads(threads):
            res = classify_projection(
                src,
                tgt,
                latents,
                classifiers=config["classifiers"],
                params=params,
                fusion=config["fusion"],
                log=log.info,
            )
        res["dataset_source"] = dataset_source
        aligned = meta["config"]
        res["params"] = {
            "protocol": config["protocol"],
            # each method's own config part (its section, a plug-in's spec, digest and options),
            # with what the classification reads of it (KEMA's variants)
            **{
                k: {**v, **config.get(k, {})} if isinstance(v, dict) else v
                for k, v in aligned.items()
                if k not in ("protocol", "methods", "arithmetic")
            },
            **{k: config[k] for k in SECTIONS},
        }
        by_method = meta["by_method"]
        res["arithmetic"] = _arithmetic_of_methods(by_method, paths)
        made = arithmetic.record(threads=threads)
        res["machine"] = {"align": _per_method(by_method, "machine"), "classify": made["machine"]}
        res["code"] = {"align": _per_method(by_method, "code"), "classify": made["code"]}
        res.update(extra or {})
        write_json(output, res)  # no timings inside: same config and seed give the same bytes
        fused = {}
        for r in res["records"]:
            if r["modality"] == "fused" and r["classifier"] == first:
                fused.setdefault(r["condition"], []).append(r["accuracy"])
        # mean ± std over repeats with np.std's ddof 0, as the authors' harness reports a projection
        summary = ", ".join(f"{c} {100 * np.mean(v):.1f} ± {100 * np.std(v):.1f} %" for c, v in fused.items())
        log.info(
            f"{source} -> {target} [{setting}{note}, protocol {params.variant}] classified in "
            f"{time.perf_counter() - t0:.1f} s: {summary} (fused {first.upper()}, mean ± std over "
            f"{len(res['splits'])} repeats, ddof 0)"
        )


def _check_methods_aligned(meta: dict, config: dict, paths) -> None:
    """Refuse latents that are not those of exactly the configured methods."""
    if sorted(meta["methods"]) != sorted(config["methods"]):
        raise ValueError(
            f"{paths[0]}: latents of the methods {meta['methods']}, but the run classifies {list(config['methods'])}"
        )


def _arithmetic_of_methods(by_method: dict, paths) -> dict:
    """The one ``arithmetic`` entry of a projection's result: that of the methods that said
    where they computed (TL: device, precision), else every method's (which must agree); the
    methods of one result file must share the arithmetic's mode and pins."""
    said = [(m, r) for m, r in by_method.items() if r.get("run_recorded")]
    entries = said or list(by_method.items())
    modes = {(r["arithmetic"] or {}).get("mode") for r in by_method.values()}
    if len(modes) > 1:
        raise ValueError(f"{paths[0]}: its methods were aligned in different arithmetics ({sorted(map(str, modes))})")
    return arithmetic.common((f"latents of {m}", r["arithmetic"]) for m, r in entries)


def _per_method(by_method: dict, key: str):
    """``{method: record[key]}``, or the one record where all methods share it (one file)."""
    values = {m: r.get(key) for m, r in by_method.items()}
    distinct = {json.dumps(v, sort_keys=True) for v in values.values()}
    return next(iter(values.values())) if len(distinct) == 1 else values


def illustrative_latents(
    *, source_features, target_features, illustrative, figure, config, setting, threads, log, log_every=None
):
    """Latent features of the illustrative projection (Fig. 2) in ``setting``, as one npz ``illustrative``."""
    from .evaluation import alignment
    from .evaluation.params import ProtocolParams

    params = ProtocolParams.from_config(_logging(config, log_every))
    with limited_threads(threads):
        res = alignment.illustrative_latents(
            load_features(source_features),
            load_features(target_features),
            source=figure["illustrative_source"],
            target=figure["illustrative_target"],
            modality=figure["illustrative_modality"],
            params=params,
            setting=setting,
            log=log.info,
        )
    rec = arithmetic.record(**res.pop("tl_run"), threads=threads)
    write_npz(
        illustrative,
        **{
            k: (np.asarray(v).astype(str) if k.endswith("object") or isinstance(v, (str, list)) else v)
            for k, v in res.items()
        },
        **{k: _meta_array(v) for k, v in rec.items()},
    )
    log.info(f"illustrative latents of {res['source']} -> {res['target']} ({res['modality']}) written")


# ---------------------------------------------------------------- multi-source transfer
def _load_group(source_features, target_features):
    """The sources' and the target's features, and the sources pooled over their common rows."""
    from .evaluation.multi_source import group_rows, pool_contexts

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
    from .evaluation.multi_source import align_group
    from .evaluation.params import ProtocolParams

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
    (baseline 2 trains on every source's rows; see :func:`classify`)."""
    from .vocabulary import group_id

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


# ---------------------------------------------------------------- tables and figures
def _provenance_line(provenance: dict, entries) -> str:
    """The provenance line of a table or figure made from the ``(file, arithmetic entry)`` pairs
    ``entries``: the run's provenance and their one arithmetic (two arithmetics are refused)."""
    from .provenance import describe

    return describe({**provenance, "arithmetic": arithmetic.label(arithmetic.common(entries))})


def _tapped(paths, entries: list):
    """``(path, result dict)`` of each result file, appending its ``(path, arithmetic entry)`` to ``entries``."""
    from .reporting.tables import read_json

    for p in paths:
        data = read_json(p)
        entries.append((p, data.get("arithmetic")))
        yield p, data


def _write_tables(built: dict, paths: dict, line: str):
    """Write each table of ``built`` to its (csv, md, tex) ``paths[name]``, labelled ``tab:<name>``."""
    from .reporting import tables

    for name, table in built.items():
        csv, md, tex = paths[name]
        tables.write_table(table, csv=csv, markdown=md, latex=tex, label=f"tab:{name}", provenance=line)


def make_table1(
    *,
    recognition,
    all_behaviors,
    table1_recognition_csv,
    table1_recognition_md,
    table1_recognition_tex,
    provenance,
    log,
):
    """Table I (recognition per context, and per tool over all behaviors) as CSV, Markdown and LaTeX."""
    from .reporting import tables

    contexts = tables.read_recognition(recognition)
    table = tables.table1(contexts, tables.read_recognition(all_behaviors))
    paths = {"table1_recognition": (table1_recognition_csv, table1_recognition_md, table1_recognition_tex)}
    line = _provenance_line(provenance, [(p, d.get("arithmetic")) for p, d in zip(recognition, contexts)])
    _write_tables({"table1_recognition": table}, paths, line)
    log.info(f"Table I from {len(recognition)} contexts and {len(all_behaviors)} tools")


def summarize_transfer(*, transfer, summary, provenance, log):
    """The transfer summary ``summary`` (one tidy CSV, fractions) of the per-projection result files ``transfer``."""
    from .reporting import tables

    entries = []
    frame = tables.transfer_summary(tables.records_frame(_tapped(transfer, entries)))
    tables.write_summary(summary, frame, _provenance_line(provenance, entries))
    log.info(f"transfer summary of {len(transfer)} projection files: {len(frame)} rows")


def make_transfer_tables(
    *,
    summary,
    table2_transfer_csv,
    table2_transfer_md,
    table2_transfer_tex,
    table3_delta_csv,
    table3_delta_md,
    table3_delta_tex,
    ablations_csv,
    ablations_md,
    ablations_tex,
    fusion_csv,
    fusion_md,
    fusion_tex,
    delta_matrix_csv,
    contexts,
    provenance,
    std_ddof,
    n_novel,
    chance_alpha,
    log,
    methods=(),
    labels=None,
    delta_matrix_methods=(),
):
    """Tables II and III, the ablations, the fusion rules and the AΔ matrix from the transfer summary.

    ``std_ddof`` is the ddof of every ± (a std over projections); a condition not above chance
    (1 / ``n_novel``) at level ``chance_alpha`` is marked in the tables and logged as a warning.
    The provenance line is the summary's (it names the arithmetic of the results);
    ``provenance``, the run's, is what the report's captions read. ``methods``/``labels``: the
    configured methods in order and how to print them; ``delta_matrix_methods``: the AΔ
    matrices of the methods beyond the paper's, one per method in ``methods``' order.
    """
    from .methods import beyond_paper
    from .reporting import tables

    line = tables.read_provenance_line(summary)
    frame = tables.read_summary(summary)
    built = tables.transfer_tables(
        frame, ddof=std_ddof, chance=1.0 / n_novel, alpha=chance_alpha, methods=list(methods), labels=labels
    )
    for warning in tables.chance_conditions(built["ablations"], built["fusion"]):
        log.warning(warning)
    paths = {
        "table2_transfer": (table2_transfer_csv, table2_transfer_md, table2_transfer_tex),
        "table3_delta": (table3_delta_csv, table3_delta_md, table3_delta_tex),
        "ablations": (ablations_csv, ablations_md, ablations_tex),
        "fusion": (fusion_csv, fusion_md, fusion_tex),
    }
    _write_tables(built, paths, line)
    projections = tables.projection_summary(frame)
    tables.write_csv(delta_matrix_csv, tables.delta_matrix(projections, list(contexts)), line)
    for method, path in zip(beyond_paper(methods), delta_matrix_methods, strict=True):
        tables.write_csv(path, tables.delta_matrix(projections, list(contexts), method=method), line)
    log.info(f"tables from the summary's {len(frame)} rows: {', '.join(built)} + delta_matrix ({line})")


def make_curve(*, curve, csv, png, pdf, provenance, log):
    """The shared-object curve (``csv`` and figure) from its per-count, per-projection result files ``curve``."""
    from .reporting import figures, tables

    entries = []
    records = tables.records_frame(_tapped(curve, entries), modalities=["fused"], fields=("n_shared",))
    line = _provenance_line(provenance, entries)
    summary = tables.curve_summary(records)
    tables.write_csv(csv, summary, line)
    figures.save_figure(figures.curve_figure(summary, footer=line), png, pdf)
    log.info(
        f"shared-object curve from {len(curve)} result files: counts "
        f"{sorted(set(summary['n_shared']))}, tasks {sorted(set(summary['task']))}"
    )


def make_multi_source_table(
    *, multi, single, multi_source_csv, multi_source_md, multi_source_tex, provenance, classifier, log
):
    """The multi-source table from the groups' result files and their sources' single-source ones."""
    from .evaluation import fuse
    from .reporting import tables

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


def fig2_illustrative(*, illustrative, png, pdf, n_objects, provenance, log):
    """Fig. 2: original source, original target and shared latent features in 2-D."""
    from .reporting import figures

    d = figures.read_illustrative(illustrative)
    if "arithmetic" not in d:
        raise ValueError(f"{illustrative}: no 'arithmetic' entry (made before the arithmetic was recorded: rerun it)")
    line = _provenance_line(provenance, [(illustrative, json.loads(str(d["arithmetic"])))])
    fig = figures.fig2_illustrative(
        d["source_X"],
        d["source_object"],
        d["target_X"],
        d["target_object"],
        d["latent_source"],
        d["latent_target"],
        n_objects=n_objects,
        titles=(
            f"(A) {figures.context_title(str(d['source']), sep=' ')}",
            f"(B) {figures.context_title(str(d['target']), sep=' ')}",
            f"(C) shared latent space ({d['modality']})",
        ),
        footer=line,
    )
    figures.save_figure(fig, png, pdf)
    log.info(f"Fig. 2 written to {png} and {pdf}")


def fig3_context_map(*, summary, png, pdf, contexts, provenance, log, method=None, labels=None):
    """Fig. 3: 2-D PCA of the contexts' AΔ rows (the AΔ matrix of the transfer summary ``summary``;
    of TL, the paper's, or of ``method``, printed as ``labels`` says), with the summary's
    provenance line (``provenance``, the run's, is what the report's caption reads)."""
    from .reporting import figures, tables

    projections = tables.projection_summary(tables.read_summary(summary))
    matrix = tables.delta_matrix(projections, list(contexts), **({"method": method} if method else {}))
    footer = tables.read_provenance_line(summary)
    label = (labels or {}).get(method, method) if method else None
    figures.save_figure(figures.fig3_context_map(matrix, footer=footer, method_label=label), png, pdf)
    log.info(f"Fig. 3 written to {png} and {pdf} ({matrix.shape[0]} contexts)")


def features_figure(*, features, png, pdf, contexts, object_name, provenance, log):
    """Discretized audio/effort/force of one object in several contexts (one ``features`` file each)."""
    from .provenance import describe
    from .reporting import figures

    panels = []
    for letter, (ctx, path) in zip("ABCDEFGH", zip(contexts, features)):
        c = load_features(path)
        panels.append((figures.context_title(ctx, letter), figures.select_example(c.X, c.object, c.trial, object_name)))
    line = describe({**provenance, "arithmetic": arithmetic.label(arithmetic.record()["arithmetic"])})
    figures.save_figure(figures.features_figure(panels, footer=line), png, pdf)
    log.info(f"features figure of {object_name} in {', '.join(contexts)} written to {png} and {pdf}")


# ---------------------------------------------------------------- archive
def make_archive(*, results, data, archive, config, provenance, repo, configfiles, overrides, log):
    """The reproducibility archive ``archive`` of a run (:mod:`tooltransfer.archive`).

    ``data`` are the run's raw-data manifests (simulated) or its input files themselves;
    ``configfiles``/``overrides``: the run's config files and ``--config`` values.
    """
    from .archive import write_archive
    from .code import check_code, code_digest
    from .reporting.tables import read_json

    kinds = {"transfer": "results/transfer/", "recognition": "results/recognition/"}
    arith = {}
    for kind, folder in kinds.items():
        files = [p for p in results if p.startswith(folder) and p.endswith(".json") and "/all_behaviors/" not in p]
        if files:
            arith[kind] = arithmetic.common((p, read_json(p).get("arithmetic")) for p in files)
            check_code(((p, read_json(p).get("code")) for p in files), code_digest(repo))

    inputs = []
    for p in data:
        if str(p).endswith(".manifest.tsv"):
            lines = Path(p).read_text().splitlines()[1:]
            inputs.extend(line.split("\t")[0] for line in lines)
        inputs.append(p)
    prefix = Path(archive).name.removesuffix(".tar.gz")
    manifest = write_archive(
        archive,
        results,
        inputs,
        config,
        provenance,
        repo,
        prefix,
        configfiles=configfiles,
        overrides=overrides,
        arithmetic=arith,
    )
    log.info(
        f"archive {archive}: {len(manifest['results'])} result files, {manifest['n_input_files']} "
        f"input checksums, code {manifest['code']}"
    )


# ---------------------------------------------------------------- benchmark
def benchmark_early_exit(*, source, target, result, bench, config, modalities, log):
    """One paper-size projection job (features of the ``source`` and ``target`` contexts) trained
    with tl.early_exit never and exact, as the JSON ``result``."""
    from .evaluation.params import ProtocolParams
    from .lab.freeze import early_exit_benchmark, projection_tl_job

    params = ProtocolParams.from_config({**config, "protocol": {**config["protocol"], "repeats": bench["repeats"]}})
    tl = {**params.tl, "epochs": bench["epochs"]}
    src, tgt = load_features(source), load_features(target)
    mods = [m for m in modalities if m in src.X and m in tgt.X]
    job = projection_tl_job(
        src, tgt, source=bench["source"], target=bench["target"], modalities=mods, params=params, setting="aug"
    )
    log.info(
        "%s -> %s [aug]: %d encoders, %d epochs, trained with the early exit never and exact in %s at %s threads",
        bench["source"],
        bench["target"],
        len(job["seeds"]),
        tl["epochs"],
        "/".join(bench["precisions"]),
        "/".join(map(str, bench["threads"])),
    )
    precisions, held = list(bench["precisions"]), {}
    if arithmetic.mode() == "reproducible":  # its pins cap bf16 to AVX2: not the fast arithmetic's speed
        held = {p: "arithmetic reproducible computes in fp32 (arithmetic: fast benchmarks bf16)" for p in precisions}
        held.pop("fp32", None)
        precisions = [p for p in precisions if p not in held]
        for p, why in held.items():
            log.info("precision %s left out: %s", p, why)
    res = early_exit_benchmark(job, threads=bench["threads"], precisions=precisions, log=log.info, **tl)
    res["precisions_left_out"] = {**held, **res["precisions_left_out"]}
    write_json(
        result,
        {
            "source": bench["source"],
            "target": bench["target"],
            "setting": "aug",
            "tl": {k: (list(v) if isinstance(v, tuple) else v) for k, v in tl.items()},
            **res,
            **arithmetic.record(device=tl.get("device", "cpu"), threads=max(bench["threads"])),
        },
    )


def benchmark(*, result, n_encoders, threads, device, precision, log):
    """TL throughput (naive loop vs stacked model) and KEMA time at paper size, as one JSON
    (``device``/``precision``: the run's ``tl`` values, as the arithmetic resolved them)."""
    from .lab.bench import tl_throughput
    from .methods.kema import kema_timing

    log.info("training %d paper-size encoders the naive way and stacked (%d threads)", n_encoders, threads)
    tl = tl_throughput(n_encoders=n_encoders, threads=threads, device=device, precision=precision)
    log.info(
        "TL: naive %.1f s/encoder, stacked %.1f s/encoder (%s): %.2fx",
        tl["naive"]["s_per_encoder"],
        tl["stacked"]["s_per_encoder"],
        tl["dtype"],
        tl["ratio"],
    )
    km = kema_timing(blas_threads=1)
    log.info("KEMA at paper size: %.3f s per call (median of %d)", km["median_s"], km["repeats"])
    write_json(result, {"tl_throughput": tl, "kema": km, **arithmetic.record(device=device, threads=threads)})

"""Steps of workflow/rules/transfer.smk (the curve's rules run them too): a projection's
alignment by its methods, its classification, and the illustrative latents of Fig. 2."""

from __future__ import annotations

import json
import time

import numpy as np

from .. import arithmetic
from ..io.results import read_intermediate, write_json, write_npz
from ..methods import uses_torch
from ..threads import limited_threads
from .common import _aligned_config, _logging, _meta_array, _record_arithmetic, load_features


def _settings(settings, setting) -> list:
    """The settings of a transfer job: its ``settings`` param, or the one ``setting`` wildcard."""
    return list(settings) if settings is not None else [setting]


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
    from ..evaluation.alignment import align_projection
    from ..evaluation.params import ProtocolParams

    if method is not None and list(config["methods"]) != [method]:
        raise ValueError(f"config: the alignment of {method} reads the config of {config['methods']}")
    params = ProtocolParams.from_config(_logging(config, log_every))
    src, tgt = load_features(source_features), load_features(target_features)
    mods = [m for m in modalities if m in src.X and m in tgt.X]
    torch = uses_torch(config["methods"])
    for setting_, latent_path in zip(_settings(settings, setting), latent, strict=True):
        t0 = time.perf_counter()
        with limited_threads(threads, torch=torch):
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
    from ..evaluation.classification import classify_projection
    from ..evaluation.classify import SECTIONS
    from ..evaluation.latent import Latents, merge
    from ..evaluation.params import ProtocolParams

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
    """Refuse latents of a method the run does not configure (a multi-source group's hold
    TL's alone)."""
    other = [m for m in meta["methods"] if m not in config["methods"]]
    if other:
        raise ValueError(
            f"{paths[0]}: latents of the method {other[0]!r}, which the run does not configure "
            f"(methods: {list(config['methods'])})"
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
    from ..evaluation import alignment
    from ..evaluation.params import ProtocolParams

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

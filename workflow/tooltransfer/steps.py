"""One function per workflow step: read the step's inputs, call the library, write its outputs.

workflow/scripts/<rule>.py only unpack ``snakemake`` and call one of these, so every step can
also be run (and tested) without Snakemake.
"""

from __future__ import annotations

import contextlib
import shutil
import tarfile
import time
import zipfile
from pathlib import Path

import numpy as np

from . import layout
from .io.results import read_npz, write_json, write_npz


@contextlib.contextmanager
def limited_threads(threads: int):
    """Limit torch and BLAS/OpenMP threads of this process to ``threads``."""
    import torch
    from threadpoolctl import threadpool_limits

    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        with threadpool_limits(limits=threads):
            yield
    finally:
        torch.set_num_threads(before)


# ---------------------------------------------------------------- data sources
def simulate_tool(root, tool, behaviors, objects, trials, seed, length_scale, manifest, log):
    """Write the simulated raw recordings of one tool, then the manifest of the files written."""
    from .io.atomic import write_text
    from .simulate import write_tool

    t0 = time.perf_counter()
    paths = write_tool(root, tool, behaviors, objects, range(trials), seed, length_scale)
    write_text(manifest, "path\tbytes\n" + "".join(f"{p}\t{Path(p).stat().st_size}\n" for p in paths))
    log.info(
        f"simulated ur5_{tool}: {len(behaviors)} behaviors x {len(objects)} objects x "
        f"{trials} trials in {time.perf_counter() - t0:.1f} s (length_scale {length_scale})"
    )


def download_dataset(url, sha256, output, log):
    """Fetch the dataset file, verified against its sha256."""
    from .download import fetch

    log.info(f"downloading {url} -> {output}")
    fetch(url, sha256, Path(output))
    log.info("checksum verified")


def unpack_archive(archive, dest, log):
    """Unpack a .zip/.tar(.gz) of the raw layout into ``dest`` (refusing unsafe member paths).

    An archive whose top level is one folder holding the ``ur5_<tool>`` folders is unpacked so
    that ``dest`` holds the ``ur5_<tool>`` folders directly.
    """
    dest = Path(dest)
    tmp = dest.with_name(dest.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        if str(archive).lower().endswith(".zip"):
            with zipfile.ZipFile(archive) as zf:
                for name in zf.namelist():
                    p = Path(name)
                    if p.is_absolute() or ".." in p.parts:
                        raise ValueError(f"{archive}: refusing unsafe member path {name!r}")
                zf.extractall(tmp)
        else:
            with tarfile.open(archive) as tf:
                tf.extractall(tmp, filter="data")
        top = [p for p in tmp.iterdir() if not p.name.startswith(".")]
        root = tmp
        if len(top) == 1 and top[0].is_dir() and not top[0].name.startswith("ur5_"):
            root = top[0]
        if not any(p.name.startswith("ur5_") for p in root.iterdir()):
            raise ValueError(f"{archive}: no ur5_<tool> folders at its top level")
        shutil.rmtree(dest, ignore_errors=True)
        root.rename(dest)
    except (tarfile.TarError, zipfile.BadZipFile, EOFError) as err:
        raise ValueError(f"{archive}: not a readable archive ({err})") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    log.info(f"unpacked {archive} into {dest}")


# ---------------------------------------------------------------- features
def featurize_context(root, tool, behavior, objects, modalities, recipe, output, log):
    """Discretized features of one context from its raw recordings."""
    from .features import featurize_trials
    from .io.raw import scan_context
    from .io.store import save_context

    t0 = time.perf_counter()
    trials = scan_context(root, tool, behavior, objects)
    feats = featurize_trials(trials, modalities, recipe)
    save_context(output, feats["X"], feats["object"], feats["trial"])
    dims = {m: x.shape[1] for m, x in feats["X"].items()}
    log.info(f"{tool} {behavior}: {len(trials)} trials -> {dims} in {time.perf_counter() - t0:.1f} s")


def import_features(pickle_path, contexts, objects, modalities, outputs, log):
    """Per-context feature files from a released (or compatible) discretized pickle."""
    from .io.store import discretized_to_contexts, read_discretized, save_context

    data = discretized_to_contexts(read_discretized(pickle_path))
    for context, out in zip(contexts, outputs):
        cd = data[layout.split_context(context)]
        keep = np.isin(cd.object, objects)
        X = {m: cd.X[m][keep] for m in modalities if m in cd.X}
        save_context(out, X, cd.object[keep], cd.trial[keep])
        log.info(f"{context}: {int(keep.sum())} rows, {', '.join(f'{m} D={x.shape[1]}' for m, x in X.items())}")


# ---------------------------------------------------------------- recognition (Table I)
def recognize(features, context, config, modalities, source_kind, json_out, folds_out, threads, log):
    """Table I accuracy of one context; the folds' probabilities for the all-behaviors fusion."""
    from .io.store import load_context
    from .protocol import ProtocolParams, recognize_context

    data = load_context(features)
    params = ProtocolParams.from_config(config)
    mods = [m for m in modalities if m in data.X]
    t0 = time.perf_counter()
    with limited_threads(threads):
        res = recognize_context(
            data,
            modalities=mods,
            params=params,
            context=context,
            augment_train=config["recognition"]["augment"],
            device=config["tl"]["device"],
        )
    tool, behavior = layout.split_context(context)
    write_npz(folds_out, **_folds_arrays(res["folds"], mods))
    write_json(
        json_out,
        {
            "tool": tool,
            "behavior": behavior,
            "dataset_source": source_kind,
            "modalities": mods,
            "objects": res["objects"],
            "records": res["records"],
            "accuracy": res["accuracy"],
        },
    )
    log.info(
        f"{context}: fused accuracy {100 * res['accuracy']:.2f} % over {params.folds} folds "
        f"in {time.perf_counter() - t0:.1f} s"
    )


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


def recognize_tool(folds_paths, tool, objects, source_kind, output, log):
    """All-behaviors fusion of one tool (Table I, bottom row)."""
    from .protocol import fuse_contexts

    per_context = [_folds_from_arrays(read_npz(p)) for p in folds_paths]
    res = fuse_contexts(per_context, list(objects))
    write_json(
        output,
        {
            "tool": tool,
            "dataset_source": source_kind,
            "n_contexts": len(per_context),
            "records": res["records"],
            "accuracy": res["accuracy"],
        },
    )
    log.info(f"{tool}: all-behaviors fused accuracy {100 * res['accuracy']:.2f} %")


# ---------------------------------------------------------------- transfer
def align(
    source_features, target_features, source, target, setting, config, modalities, output, threads, log, n_shared=None
):
    """The latent rows of one projection in one setting (TL encoders and KEMA), as one npz.

    ``config``: the alignment's part of the config (:func:`tooltransfer.plan.align_config`);
    ``n_shared``: align with only the first n shared objects of each repeat (the curve).
    """
    from .io.store import load_context
    from .protocol import ProtocolParams, align_projection

    params = ProtocolParams.from_config(config)
    src, tgt = load_context(source_features), load_context(target_features)
    mods = [m for m in modalities if m in src.X and m in tgt.X]
    t0 = time.perf_counter()
    with limited_threads(threads):
        latents = align_projection(
            src,
            tgt,
            source=source,
            target=target,
            setting=setting,
            modalities=mods,
            methods=config["methods"],
            params=params,
            n_shared=n_shared,
            log=log.info,
        )
    latents.meta["config"] = {k: config[k] for k in ("protocol", "tl", "kema")}
    write_npz(output, **latents.to_arrays())
    log.info(
        f"{source} -> {target} [{setting}] aligned in {time.perf_counter() - t0:.1f} s: "
        f"{len(latents.train)} latent training sets, {len(latents.test)} latent test sets"
    )


def classify(
    latent_paths,
    source_features,
    target_features,
    source,
    target,
    settings,
    config,
    modalities,
    source_kind,
    outputs,
    threads,
    log,
):
    """Every classifier, condition and fusion rule of one projection, one result file per setting.

    ``latent_paths`` / ``outputs``: one per setting of ``settings``; ``config``: the
    classification's part of the config (:func:`tooltransfer.plan.classify_config`).
    """
    from .io.store import load_context

    src, tgt = load_context(source_features), load_context(target_features)
    _classify_latents(
        src, tgt, latent_paths, source, target, settings, config, modalities, source_kind, outputs, threads, log
    )


def _classify_latents(
    src, tgt, latent_paths, source, target, settings, config, modalities, source_kind, outputs, threads, log, extra=None
):
    """:func:`classify` of loaded features (``src``: one source context, or a group's sources
    pooled); ``extra``: fields added to every result file."""
    from .classify import SECTIONS
    from .latent import Latents
    from .protocol import ProtocolParams, classify_projection

    params = ProtocolParams.from_config(config)
    first = config["classifiers"][0]
    for setting, latent_path, output in zip(settings, latent_paths, outputs, strict=True):
        latents = Latents.from_arrays(read_npz(latent_path), where=str(latent_path))
        meta = latents.meta
        if (meta["source"], meta["target"], meta["setting"]) != (source, target, setting):
            raise ValueError(
                f"{latent_path}: latents of {meta['source']} -> {meta['target']} [{meta['setting']}], "
                f"not of {source} -> {target} [{setting}]"
            )
        missing = [m for m in meta["modalities"] if m not in modalities]
        if missing:
            raise ValueError(f"{latent_path}: modality {missing[0]} is not one of the run's {list(modalities)}")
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
        res["dataset_source"] = source_kind
        aligned = meta["config"]
        res["params"] = {
            "protocol": config["protocol"],
            "tl": aligned["tl"],
            "kema": {**aligned["kema"], **config["kema"]},
            **{k: config[k] for k in SECTIONS},
        }
        res.update(extra or {})
        write_json(output, res)  # no timings inside: same config and seed give the same bytes
        fused = {}
        for r in res["records"]:
            if r["modality"] == "fused" and r["classifier"] == first:
                fused.setdefault(r["condition"], []).append(r["accuracy"])
        # mean ± std over repeats with np.std's ddof 0, as the authors' harness reports a projection
        summary = ", ".join(f"{c} {100 * np.mean(v):.1f} ± {100 * np.std(v):.1f} %" for c, v in fused.items())
        log.info(
            f"{source} -> {target} [{setting}, protocol {params.variant}] classified in "
            f"{time.perf_counter() - t0:.1f} s: {summary} (fused {first.upper()}, mean ± std over "
            f"{len(res['splits'])} repeats, ddof 0)"
        )


def illustrative(source_features, target_features, figure, config, output, threads, log):
    """Latent features of the illustrative projection (Fig. 2)."""
    from .io.store import load_context
    from .protocol import ProtocolParams, illustrative_latents

    params = ProtocolParams.from_config(config)
    with limited_threads(threads):
        res = illustrative_latents(
            load_context(source_features),
            load_context(target_features),
            source=figure["illustrative_source"],
            target=figure["illustrative_target"],
            modality=figure["illustrative_modality"],
            params=params,
            log=log.info,
        )
    write_npz(
        output,
        **{
            k: (np.asarray(v).astype(str) if k.endswith("object") or isinstance(v, (str, list)) else v)
            for k, v in res.items()
        },
    )
    log.info(f"illustrative latents of {res['source']} -> {res['target']} ({res['modality']}) written")


# ---------------------------------------------------------------- multi-source transfer
def _load_group(source_features, target_features):
    """The sources' and the target's features, and the sources pooled over their common rows."""
    from .io.store import load_context
    from .multi_source import group_rows, pool_contexts

    srcs, tgt = [load_context(p) for p in source_features], load_context(target_features)
    return srcs, tgt, pool_contexts(srcs, *group_rows(srcs, tgt), names=[str(p) for p in source_features])


def align_multi_source(
    *, source_features, target_features, sources, target, group, setting, config, modalities, latent, threads, log
):
    """The TL latent rows of one multi-source group in one setting (:func:`tooltransfer.multi_source.align_group`)."""
    from .multi_source import align_group
    from .protocol import ProtocolParams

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
            params=ProtocolParams.from_config(config),
            log=log.info,
        )
    latents.meta.update(group=group, config={k: config[k] for k in ("protocol", "tl", "kema")})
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
    from .multi_source import group_id

    _, tgt, pooled = _load_group(source_features, target_features)
    extra = {"group": group, "sources": list(sources)}
    _classify_latents(
        pooled, tgt, latent, group_id(sources), target, settings, config, modalities, dataset_source, results, threads,
        log, extra=extra,
    )  # fmt: skip


# ---------------------------------------------------------------- tables and figures
def _write_tables(built: dict, outdir, line: str):
    from . import tables

    for name, table in built.items():
        tables.write_table(
            table,
            csv=Path(outdir) / f"{name}.csv",
            markdown=Path(outdir) / f"{name}.md",
            latex=Path(outdir) / f"{name}.tex",
            label=f"tab:{name}",
            provenance=line,
        )


def make_table1(recognition_paths, all_behavior_paths, provenance, outdir, log):
    """Table I (recognition per context, and per tool over all behaviors)."""
    from . import tables
    from .provenance import describe

    table = tables.table1(tables.read_recognition(recognition_paths), tables.read_recognition(all_behavior_paths))
    _write_tables({"table1_recognition": table}, outdir, describe(provenance))
    log.info(f"Table I from {len(recognition_paths)} contexts and {len(all_behavior_paths)} tools")


def make_transfer_tables(transfer_paths, contexts, provenance, outdir, log, std_ddof=1):
    """Tables II and III, the ablations, the fusion rules and the AΔ matrix from the
    per-projection result files.

    ``std_ddof`` is the ddof of every ± (a std over projections). The fusion table shows the
    main setting (aug, where the run has it).
    """
    from . import fuse, tables
    from .provenance import describe

    line = describe(provenance)
    records = tables.load_transfer_records(transfer_paths, modalities=[fuse.fused_modality(r) for r in fuse.RULES])
    summary = tables.projection_summary(records)
    settings = set(summary["setting"])
    main = "aug" if "aug" in settings else sorted(settings)[0]
    built = {
        "table2_transfer": tables.table2(summary, ddof=std_ddof),
        "table3_delta": tables.table3(summary, ddof=std_ddof),
        "ablations": tables.ablations(summary, ddof=std_ddof),
        "fusion": tables.fusion_table(tables.fusion_summary(records), setting=main, ddof=std_ddof),
    }
    _write_tables(built, outdir, line)
    tables.write_csv(Path(outdir) / "delta_matrix.csv", tables.delta_matrix(summary, list(contexts)), line)
    log.info(f"tables from {len(transfer_paths)} projection files: {', '.join(built)} + delta_matrix ({line})")


def make_curve(curve_paths, provenance, csv, stem, log):
    """The shared-object curve (CSV and figure) from its per-count, per-projection result files."""
    from . import figures, tables
    from .provenance import describe

    line = describe(provenance)
    records = tables.load_transfer_records(curve_paths, modalities=["fused"], fields=("n_shared",))
    summary = tables.curve_summary(records)
    tables.write_csv(csv, summary, line)
    figures.save_figure(figures.curve_figure(summary, footer=line), stem)
    log.info(
        f"shared-object curve from {len(curve_paths)} result files: counts "
        f"{sorted(set(summary['n_shared']))}, tasks {sorted(set(summary['task']))}"
    )


def make_multi_source_table(
    *, multi, single, multi_source_csv, multi_source_md, multi_source_tex, provenance, classifier, log
):
    """The multi-source table from the groups' result files and their sources' single-source ones."""
    from . import fuse, tables
    from .provenance import describe

    line = describe(provenance)
    table = tables.multi_source_table(
        tables.load_transfer_records(multi, modalities=[fuse.FUSED], fields=("group",)),
        tables.load_transfer_records(single, modalities=[fuse.FUSED]),
        classifier=classifier,
    )
    tables.write_table(
        table,
        csv=multi_source_csv,
        markdown=multi_source_md,
        latex=multi_source_tex,
        label="tab:multi_source",
        provenance=line,
    )
    log.info(f"multi-source table from {len(multi)} group files and {len(single)} single-source files ({line})")


def make_fig2(illustrative_npz, provenance, stem, n_objects, log):
    """Fig. 2: original source, original target and shared latent features in 2-D."""
    from . import figures
    from .provenance import describe

    d = figures.read_illustrative(illustrative_npz)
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
        footer=describe(provenance),
    )
    figures.save_figure(fig, stem)
    log.info(f"Fig. 2 written to {stem}.png/.pdf")


def make_fig3(delta_csv, contexts, provenance, stem, log):
    """Fig. 3: 2-D PCA of the contexts' AΔ rows (the matrix read back from its tidy CSV)."""
    from . import figures, tables
    from .provenance import describe

    long = tables.read_csv(delta_csv)
    matrix = long.pivot(index="source", columns="target", values="delta_percent") / 100.0
    matrix = matrix.reindex(index=list(contexts), columns=list(contexts))
    figures.save_figure(figures.fig3_context_map(matrix, footer=describe(provenance)), stem)
    log.info(f"Fig. 3 written to {stem}.png/.pdf ({matrix.shape[0]} contexts)")


def make_features_figure(feature_paths, contexts, object_name, provenance, stem, log):
    """Discretized audio/effort/force of one object in several contexts."""
    from . import figures
    from .io.store import load_context
    from .provenance import describe

    panels = []
    for letter, (ctx, path) in zip("ABCDEFGH", zip(contexts, feature_paths)):
        c = load_context(path)
        panels.append((figures.context_title(ctx, letter), figures.select_example(c.X, c.object, c.trial, object_name)))
    figures.save_figure(figures.features_figure(panels, footer=describe(provenance)), stem)
    log.info(f"features figure of {object_name} in {', '.join(contexts)} written to {stem}.png/.pdf")


# ---------------------------------------------------------------- archive
def archive(result_files, input_lists, config, provenance, repo, output, log):
    """The reproducibility archive of a run (results, config, versions, checksums, code version).

    ``input_lists`` are the run's raw-data manifests (simulated) or its input files themselves.
    """
    from .archive import write_archive

    inputs = []
    for p in input_lists:
        if str(p).endswith(".manifest.tsv"):
            lines = Path(p).read_text().splitlines()[1:]
            inputs.extend(line.split("\t")[0] for line in lines)
        inputs.append(p)
    prefix = Path(output).name.removesuffix(".tar.gz")
    manifest = write_archive(output, result_files, inputs, config, provenance, repo, prefix)
    log.info(
        f"archive {output}: {len(manifest['results'])} result files, {manifest['n_input_files']} "
        f"input checksums, code {manifest['code']}"
    )


# ---------------------------------------------------------------- benchmark
def benchmark(n_encoders, threads, output, log):
    """TL throughput (naive loop vs stacked model) and KEMA time at paper size, as one JSON."""
    from .bench import tl_throughput
    from .kema import kema_timing

    log.info("training %d paper-size encoders the naive way and stacked (%d threads)", n_encoders, threads)
    tl = tl_throughput(n_encoders=n_encoders, threads=threads)
    log.info(
        "TL: naive %.1f s/encoder, stacked %.1f s/encoder (%s): %.2fx",
        tl["naive"]["s_per_encoder"],
        tl["stacked"]["s_per_encoder"],
        tl["dtype"],
        tl["ratio"],
    )
    km = kema_timing(blas_threads=1)
    log.info("KEMA at paper size: %.3f s per call (median of %d)", km["median_s"], km["repeats"])
    write_json(output, {"tl_throughput": tl, "kema": km})

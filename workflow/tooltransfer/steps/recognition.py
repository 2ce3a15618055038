"""Steps of workflow/rules/recognition.smk: Table I's recognition per context and the
all-behaviors fusion of each tool."""

from __future__ import annotations

import json
import time

import numpy as np

from .. import arithmetic, vocabulary
from ..io.results import read_npz, write_json, write_npz
from ..threads import limited_threads
from .common import _meta_array, load_features


def recognize_context(*, features, json, folds, tool, behavior, config, modalities, dataset_source, threads, log):
    """Table I accuracy of one context; the folds' probabilities for the all-behaviors fusion."""
    from ..device import select_device
    from ..evaluation.params import ProtocolParams
    from ..evaluation.recognition import recognize_context as recognize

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
    from ..evaluation.recognition import fuse_contexts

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

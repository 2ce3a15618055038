"""Helpers of several step modules: a context's features (refused in another arithmetic), the
job records and config parts the alignments write, and the provenance line of tables and figures."""

from __future__ import annotations

import json

import numpy as np

from .. import arithmetic


def load_features(path):
    """One context's features file, refused if it records another arithmetic than this job's."""
    from ..io.store import load_context

    data = load_context(path)
    arithmetic.check_made_in_this_arithmetic(data.meta, path)
    return data


def _meta_array(meta) -> np.ndarray:
    """A JSON record as an npz entry (digests leave its ``machine`` and ``code`` out)."""
    return np.array(json.dumps(meta, sort_keys=True))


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


def _provenance_line(provenance: dict, entries) -> str:
    """The provenance line of a table or figure made from the ``(file, arithmetic entry)`` pairs
    ``entries``: the run's provenance and their one arithmetic (two arithmetics are refused)."""
    from ..provenance import describe

    return describe({**provenance, "arithmetic": arithmetic.label(arithmetic.common(entries))})


def _tapped(paths, entries: list):
    """``(path, result dict)`` of each result file, appending its ``(path, arithmetic entry)`` to ``entries``."""
    from ..reporting.tables import read_json

    for p in paths:
        data = read_json(p)
        entries.append((p, data.get("arithmetic")))
        yield p, data

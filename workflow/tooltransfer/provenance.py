"""Where a result came from: dataset source, configuration, repeats and seed.

Every table caption and figure footer carries :func:`describe` of the provenance dict, so a
number computed on simulated data can never pass for one of the paper's.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import PurePath

from .evaluation import variants

DATASET_SOURCES = ("simulated", "raw", "features", "download")
KEYS = ("dataset_source", "config_name", "config_sha256", "repeats", "seed", "simulated", "variant", "overrides")


def config_sha256(config: dict) -> str:
    """First 12 hex digits of the sha256 of ``json.dumps(config, sort_keys=True)``."""
    text = json.dumps(config, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]


def _lookup(config: dict, key: str):
    """``config[key]``, else ``config["protocol"][key]``, else None."""
    if key in config:
        return config[key]
    protocol = config.get("protocol")
    if isinstance(protocol, dict) and key in protocol:
        return protocol[key]
    return None


def make_provenance(
    config: dict,
    config_name: str,
    dataset_source: str,
    repeats: int | None = None,
    seed: int | None = None,
    left_out=(),
) -> dict:
    """The provenance dict of a run.

    ``repeats`` and ``seed`` default to ``config["repeats"]`` / ``config["seed"]``, else
    ``config["protocol"]["repeats"]`` / ``config["protocol"]["seed"]`` (None if absent).
    ``left_out`` names the configured contexts and modalities that the data do not hold; when
    there are any, they are the dict's ``left_out`` entry (after :data:`KEYS`).
    """
    if dataset_source not in DATASET_SOURCES:
        raise ValueError(f"dataset_source: {dataset_source!r} is not one of {', '.join(DATASET_SOURCES)}")
    if not isinstance(config, dict):
        raise TypeError(f"config: expected a dict, got {type(config).__name__}")
    repeats = _lookup(config, "repeats") if repeats is None else repeats
    seed = _lookup(config, "seed") if seed is None else seed
    variant = _lookup(config, "variant")
    prov = {
        "dataset_source": dataset_source,
        "config_name": str(config_name),
        "config_sha256": config_sha256(config),
        "repeats": None if repeats is None else int(repeats),
        "seed": None if seed is None else int(seed),
        "simulated": dataset_source == "simulated",
        "variant": None if variant is None else str(variant),
        "overrides": [] if variant is None else variants.overrides(config, str(variant)),
    }
    if left_out:
        prov["left_out"] = list(left_out)
    return prov


def describe(prov: dict) -> str:
    """One line, e.g. ``"SIMULATED data · config default (3f2a1b…) · 10 repeats · seed 0 ·
    protocol released · arithmetic reproducible (fp32, AVX2)"``; decisions set against the
    variant follow it in parentheses; the arithmetic, where ``prov`` names one, ends it."""
    missing = [k for k in ("dataset_source", "config_name", "config_sha256") if k not in prov]
    if missing:
        raise ValueError(f"provenance: missing key(s) {', '.join(missing)}")
    source = prov["dataset_source"]
    if prov.get("simulated") or source == "simulated":
        parts = ["SIMULATED data"]
    else:
        parts = [f"real data ({source})"]
    parts.append(f"config {prov['config_name']} ({str(prov['config_sha256'])[:6]}…)")
    repeats = prov.get("repeats")
    if repeats is not None:
        parts.append(f"{repeats} repeat{'s' if repeats != 1 else ''}")
    if prov.get("seed") is not None:
        parts.append(f"seed {prov['seed']}")
    if prov.get("variant"):
        changed = prov.get("overrides") or []
        parts.append(f"protocol {prov['variant']}" + (f" ({', '.join(changed)})" if changed else ""))
    if prov.get("left_out"):
        parts.append(f"not in the data: {', '.join(prov['left_out'])}")
    if prov.get("arithmetic"):
        parts.append(f"arithmetic {prov['arithmetic']}")
    return " · ".join(parts)


def layered_configfiles(configfiles, command_line) -> list[str]:
    """The config files of a run in the order their values were layered: the Snakefile's own
    ``configfile:`` (Snakemake lists it after the command line's) first, then the command line's
    in order; a file given twice counts where it was given last (the values are the same)."""
    files = [str(f) for f in configfiles]
    n = len(list(command_line))
    ordered = files[n:] + files[:n]
    seen, out = set(), []
    for f in reversed(ordered):
        key = os.path.realpath(f)
        if key not in seen:
            seen.add(key)
            out.append(f)
    return out[::-1]


def config_name_from_paths(configfiles) -> str:
    """Name of the configuration a run used, from Snakemake's ``workflow.configfiles``.

    ``"paper"`` if ``config/paper.yaml`` is among them, ``"default"`` if only
    ``config/config.yaml`` (or nothing) was given, else the stem of the last other file.
    """
    paths = [PurePath(str(p)) for p in configfiles]

    def is_config(p: PurePath, name: str) -> bool:
        return p.name == name and (p.parent.name == "config" or len(p.parts) == 1)

    if any(is_config(p, "paper.yaml") for p in paths):
        return "paper"
    custom = [p for p in paths if not is_config(p, "config.yaml")]
    return custom[-1].stem if custom else "default"


def read_provenance(path) -> dict:
    """The ``"provenance"`` entry of a result JSON file (transfer or recognition)."""
    from .io.results import read_json

    data = read_json(path)
    prov = data.get("provenance") if isinstance(data, dict) else None
    if not isinstance(prov, dict):
        raise ValueError(f"{path}: no 'provenance' object")
    return prov

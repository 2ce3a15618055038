"""What a run does, decided from the validated config (the workflow's parse-time logic).

The only file access here is discovering which contexts and modalities a user's data hold
(listing a raw folder, reading a features pickle's keys); nothing is computed on data.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import layout


class ConfigError(ValueError):
    """A config value that the schema accepts but the run cannot use."""


RAW_SIMULATED = "resources/raw/simulated"
RAW_UNPACKED = "resources/raw/unpacked"
DOWNLOAD_DIR = "resources/download"


def _archive_kind(path: str) -> str | None:
    name = path.lower()
    if name.endswith(".zip"):
        return "zip"
    if name.endswith((".tar", ".tar.gz", ".tgz")):
        return "tar"
    return None


@dataclass
class Plan:
    """The resolved data source, grid and outputs of a run."""

    source: str  # simulated | raw | features | download
    data_format: str  # raw | features: what is featurized or imported
    raw_root: str | None  # folder holding ur5_<tool>/… once available
    archive: str | None  # archive to unpack into raw_root (raw from .zip/.tar or download)
    pickle: str | None  # features pickle to import
    download: str | None  # where the download lands
    tools: list
    behaviors: list
    modalities: list
    objects: list
    contexts: list  # context ids

    def projections(self, tasks) -> list[tuple[str, str]]:
        """Unique (source, target) pairs over the requested tasks, available contexts only."""
        ctx = set(self.contexts)
        out = {}
        for task in tasks:
            for p in layout.projections(task, self.tools, self.behaviors):
                if p[0] in ctx and p[1] in ctx:
                    out[p] = None
        return list(out)


def _features_keys(path: str):
    from .io.store import read_discretized

    data = read_discretized(path)
    ctxs, mods = set(), set()
    for behavior, tools in data.items():
        for tool, modalities in tools.items():
            ctxs.add(layout.context_id(tool, behavior))
            mods.update(modalities)
    return ctxs, mods


def make_plan(config: dict) -> Plan:
    """Resolve the data source and the grid; raise ConfigError naming the key on bad values."""
    ds = config["dataset"]
    source = ds["source"]
    tools = list(config["contexts"]["tools"])
    behaviors = list(config["contexts"]["behaviors"])
    modalities = [m for m in layout.MODALITIES if m in config["contexts"]["modalities"]]
    objects = list(config["contexts"]["objects"] or layout.OBJECTS)
    objects = [o for o in layout.OBJECTS if o in objects]
    raw_root = archive = pickle = download = None
    data_format = "raw"
    if source == "simulated":
        raw_root = RAW_SIMULATED
        missing = [b for b in behaviors if b not in config["simulation"]["behaviors"]]
        if missing:
            raise ConfigError(f"contexts.behaviors: {missing} are not in simulation.behaviors")
        trials = config["simulation"]["trials"]
        if config["protocol"]["folds"] > trials:
            raise ConfigError(
                f"protocol.folds = {config['protocol']['folds']} exceeds simulation.trials = {trials}"
            )
    elif source == "raw":
        path = ds["path"]
        if not Path(path).exists():
            raise ConfigError(f"dataset.path: {path} does not exist (dataset.source is raw)")
        if Path(path).is_dir():
            raw_root = path
        elif _archive_kind(path):
            archive, raw_root = path, RAW_UNPACKED
        else:
            raise ConfigError(f"dataset.path: {path} is neither a folder nor a .zip/.tar/.tar.gz archive")
    elif source == "features":
        path = ds["path"]
        if not Path(path).is_file():
            raise ConfigError(f"dataset.path: {path} is not a file (dataset.source is features)")
        pickle, data_format = path, "features"
    elif source == "download":
        name = Path(ds["url"].split("?")[0].rstrip("/")).name or "dataset"
        download = f"{DOWNLOAD_DIR}/{name}"
        data_format = ds["format"]
        if data_format == "features":
            pickle = download
        else:
            if not _archive_kind(name):
                raise ConfigError(f"dataset.url: {ds['url']} does not name a .zip/.tar/.tar.gz archive")
            archive, raw_root = download, RAW_UNPACKED

    contexts = layout.contexts(tools, behaviors)
    if source == "features":
        have_ctx, have_mod = _features_keys(pickle)
        contexts = [c for c in contexts if c in have_ctx]
        modalities = [m for m in modalities if m in have_mod]
        if not contexts:
            raise ConfigError(f"dataset.path: {pickle} holds none of the contexts in contexts.tools × contexts.behaviors")
        if not modalities:
            raise ConfigError(f"dataset.path: {pickle} holds none of contexts.modalities")
    elif source == "raw" and raw_root and archive is None:
        contexts = [c for c in contexts if _raw_has_context(raw_root, *layout.split_context(c))]
        if not contexts:
            raise ConfigError(f"dataset.path: {raw_root} holds no ur5_<tool>/… folders for the configured contexts")
    tools = [t for t in tools if any(layout.split_context(c)[0] == t for c in contexts)]
    behaviors = [b for b in behaviors if any(layout.split_context(c)[1] == b for c in contexts)]

    n_shared = config["protocol"]["shared_objects"]
    if n_shared >= len(objects):
        raise ConfigError(
            f"protocol.shared_objects = {n_shared} must be smaller than the {len(objects)} objects "
            "used (contexts.objects)"
        )
    return Plan(source, data_format, raw_root, archive, pickle, download, tools, behaviors,
                modalities, objects, contexts)


def _raw_has_context(root: str, tool: str, behavior: str) -> bool:
    trials = Path(root, f"ur5_{tool}").glob("*/trial-*")
    return any((trial / behavior).is_dir() for trial in trials)

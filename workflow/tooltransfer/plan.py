"""What a run does, decided from the validated config (the workflow's parse-time logic).

The only file access here is discovering which contexts and modalities a user's data hold
(listing a raw folder, reading a features pickle's keys); nothing is computed on data.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import validate, vocabulary
from .errors import ConfigError
from .vocabulary import group_id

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
    left_out: tuple = ()  # configured contexts and modalities that the data do not hold
    dims: dict | None = None  # context -> modality -> D, where planning knows it

    def projections(self, tasks) -> list[tuple[str, str]]:
        """Unique (source, target) pairs over the requested tasks, available contexts only (the
        multi-source task plans groups, not projections: :func:`plan_groups`)."""
        ctx = set(self.contexts)
        out = {}
        for task in tasks:
            if task == vocabulary.MULTI_SOURCE_TASK:
                continue
            for p in vocabulary.projections(task, self.tools, self.behaviors):
                if p[0] in ctx and p[1] in ctx:
                    out[p] = None
        return list(out)


SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "config.schema.yaml"


def _key_path(path) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def load_schema(path=SCHEMA) -> dict:
    """The workflow's config JSON schema (``workflow/schemas/config.schema.yaml``), with the
    dataset's names (tools, behaviors, objects, modalities, contexts) from :mod:`.vocabulary`."""
    import yaml

    with open(path) as fh:
        spec = yaml.safe_load(fh)
    spec["$defs"].update(vocabulary.SCHEMA_DEFS)
    return spec


def validate_config(config: dict, schema=SCHEMA) -> None:
    """Check ``config`` against the workflow's JSON schema; raise ConfigError with one line.

    The line names the config key and what is wrong, e.g. ``"config protocol.repeats: 0 is
    less than the minimum of 1"`` (the most relevant error first; how many more there are).
    """
    import jsonschema

    spec = load_schema(schema)
    cls = jsonschema.validators.validator_for(spec)
    errors = list(cls(spec).iter_errors(dict(config)))
    if not errors:
        return
    best = jsonschema.exceptions.best_match(errors)
    key = _key_path(best.absolute_path)
    msg = " ".join(best.message.split())
    if len(msg) > 300:
        msg = msg[:297] + "..."
    more = f" (and {len(errors) - 1} more error{'s' if len(errors) > 2 else ''})" if len(errors) > 1 else ""
    raise ConfigError(f"config{' ' + key if key else ''}: {msg}{more}")


def layered_config(paths, overrides=None) -> dict:
    """The config Snakemake layers from the YAML files ``paths`` (in order) with the ``--config``
    values ``overrides`` over them, before :func:`resolve_config`; a file that cannot be read
    is named in one line (ValueError)."""
    import yaml
    from snakemake.utils import update_config

    config: dict = {}
    for path in paths:
        try:
            update_config(config, yaml.safe_load(Path(path).read_text(encoding="utf-8")) or {})
        except (OSError, yaml.YAMLError) as err:
            raise ValueError(f"{path}: cannot read ({' '.join(str(err).split())})") from None
    update_config(config, dict(overrides or {}))
    return config


def resolve_config(config: dict) -> dict:
    """The config every rule sees, from the layered one: ``--config`` strings typed by the
    schema, validated (ConfigError naming the key), ``null`` decisions set from
    ``protocol.variant``, ``tl`` resolved for the arithmetic, keys in the schema's order."""
    from . import arithmetic
    from .evaluation.variants import resolve
    from .overrides import typed_config

    out = {**config, **typed_config(config)}
    validate_config(out)
    out = resolve(out)
    out["tl"] = arithmetic.resolve_tl(out["arithmetic"], out["tl"])
    return schema_ordered(out)


def schema_ordered(config, schema=SCHEMA):
    """``config`` with every mapping's keys in the schema's order (keys it does not name after,
    sorted): the same values give the same config, and the same job params, whatever order the
    config files or ``--config`` gave them in."""
    spec = load_schema(schema)

    def order(value, node):
        if not isinstance(value, dict):
            return value
        props = (node or {}).get("properties", {})
        extra = (node or {}).get("additionalProperties")
        known = [k for k in props if k in value]
        rest = sorted((k for k in value if k not in props), key=str)
        return {k: order(value[k], props.get(k, extra if isinstance(extra, dict) else None)) for k in known + rest}

    return order(config, spec)


def _features_keys(path: str):
    """Contexts, modalities, objects and data of a features pickle, validated whole (errors name it)."""
    from .io.store import load_discretized

    data = load_discretized(path)
    ctxs, mods, objs = set(), set(), set()
    for (tool, behavior), cd in data.items():
        ctxs.add(vocabulary.context_id(tool, behavior))
        mods.update(cd.X)
        objs.update(cd.object.tolist())
    return ctxs, mods, objs, data


def _raw_objects(root: str, tools) -> set:
    """Object folders present under ``root`` for ``tools`` (folder names checked)."""
    from .io.raw import RawFormatError, check_root

    try:
        return check_root(root, tools)
    except RawFormatError as err:
        raise ConfigError(f"dataset.path: {err}") from None


def make_plan(config: dict) -> Plan:
    """Resolve the data source and the grid; raise ConfigError naming the key on bad values."""
    ds = config["dataset"]
    source = ds["source"]
    tools = list(config["contexts"]["tools"])
    behaviors = list(config["contexts"]["behaviors"])
    modalities = [m for m in vocabulary.MODALITIES if m in config["contexts"]["modalities"]]
    objects = list(config["contexts"]["objects"] or vocabulary.OBJECTS)
    objects = [o for o in vocabulary.OBJECTS if o in objects]
    raw_root = archive = pickle = download = None
    data_format = "raw"
    if source == "simulated":
        raw_root = RAW_SIMULATED
        missing = [b for b in behaviors if b not in config["simulation"]["behaviors"]]
        if missing:
            raise ConfigError(f"contexts.behaviors: {missing} are not in simulation.behaviors")
        trials = config["simulation"]["trials"]
        if config["protocol"]["folds"] > trials:
            raise ConfigError(f"protocol.folds = {config['protocol']['folds']} exceeds simulation.trials = {trials}")
    elif source == "raw":
        path = ds["path"]
        if not Path(path).exists():
            raise ConfigError(f"dataset.path: {path} does not exist (dataset.source is raw)")
        if Path(path).is_dir():
            from .io.raw import dataset_root

            raw_root = str(dataset_root(path))  # the ur5_<tool> folders, inside any single wrapping folder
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

    contexts = vocabulary.contexts(tools, behaviors)
    configured = contexts + modalities
    configured_objects = config["contexts"]["objects"]
    data = None
    if source == "features":
        have_ctx, have_mod, have_obj, data = _features_keys(pickle)
        contexts = [c for c in contexts if c in have_ctx]
        modalities = [m for m in modalities if m in have_mod]
        if not contexts:
            raise ConfigError(
                f"dataset.path: {pickle} holds none of the contexts in contexts.tools × contexts.behaviors"
            )
        if not modalities:
            raise ConfigError(f"dataset.path: {pickle} holds none of contexts.modalities")
        objects = [o for o in objects if o in have_obj]
        if configured_objects and len(objects) < len(configured_objects):
            absent = [o for o in configured_objects if o not in have_obj]
            raise ConfigError(f"contexts.objects: {pickle} holds no {absent[0]!r}")
    elif source == "raw" and raw_root and archive is None:
        have_obj = _raw_objects(raw_root, tools)
        contexts = [c for c in contexts if _raw_has_context(raw_root, *vocabulary.split_context(c))]
        if not contexts:
            raise ConfigError(f"dataset.path: {raw_root} holds no ur5_<tool>/… folders for the configured contexts")
        if not configured_objects:  # null: the objects the recordings hold
            objects = [o for o in objects if o in have_obj]
    tools = [t for t in tools if any(vocabulary.split_context(c)[0] == t for c in contexts)]
    behaviors = [b for b in behaviors if any(vocabulary.split_context(c)[1] == b for c in contexts)]

    left_out = tuple(x for x in configured if x not in contexts + modalities)
    plan = Plan(
        source,
        data_format,
        raw_root,
        archive,
        pickle,
        download,
        tools,
        behaviors,
        modalities,
        objects,
        contexts,
        left_out,
    )
    _validate(plan, config, data)
    if data is not None:
        plan.dims = {c: shape.dims for c, shape in validate.data_shapes(data, contexts, modalities, pickle).items()}
    elif data_format == "raw":
        plan.dims = {c: {m: d[m] for m in modalities} for c, d in validate.recipe_dims(config, contexts).items()}
    return plan


def _validate(plan: Plan, config: dict, data) -> None:
    """Refuse, before any job, what the protocol cannot run on (:mod:`tooltransfer.validate`)."""
    ds = config["dataset"]
    where = (
        "contexts.objects"
        if plan.source == "simulated" or config["contexts"]["objects"]
        else f"in {ds['path'] or ds['url']}"
    )
    validate.check_novel_objects(len(plan.objects), config["protocol"]["shared_objects"], where)
    _check_method_configs(config)
    projections = plan.projections(config["tasks"])
    if data is not None:
        validate.check_data(
            data, plan.contexts, plan.objects, plan.modalities, projections, config["protocol"]["folds"], plan.pickle
        )
        return
    if plan.data_format != "raw":
        return  # a features download: checked when it is imported
    validate.check_recipe(config, plan.contexts)
    dims = validate.recipe_dims(config, plan.contexts)
    validate.check_modalities(
        {c: validate.ContextShape({}, {m: dims[c][m] for m in plan.modalities}) for c in plan.contexts},
        projections,
        "features.overrides",
    )
    if plan.source == "raw" and plan.archive is None:
        check_raw_data(plan, config, plan.raw_root)


def check_raw_data(plan: Plan, config: dict, root: str) -> None:
    """The grid checks of a raw dataset at ``root`` (a user's folder, or an archive once unpacked)."""
    from .io.raw import RawFormatError, check_distinct_contexts

    shapes = validate.raw_shapes(root, plan.contexts, plan.modalities, config)
    validate.check_grid(
        shapes,
        objects=plan.objects,
        projections=plan.projections(config["tasks"]),
        folds=config["protocol"]["folds"],
        where=f"dataset.path: {root}",
    )
    try:  # after the folder-name checks: this one reads some files
        check_distinct_contexts(root, [vocabulary.split_context(c) for c in plan.contexts], plan.objects)
    except RawFormatError as err:
        raise ConfigError(f"dataset.path: {err}") from None


FINGERPRINT_CACHE = "resources/fingerprints.json"


def input_fingerprint(plan: Plan, config: dict, cache=FINGERPRINT_CACHE) -> str | None:
    """Content fingerprint (sha256) of the run's input archive or pickle, ``None`` for a folder.

    The jobs reading the file take it as a parameter: any change of content replans them,
    whatever its modification time (:mod:`tooltransfer.io.fingerprint`). A download not yet
    fetched has its required ``dataset.sha256``; a file on disk whose content differs from a
    given ``dataset.sha256`` (downloaded or local) is refused (ConfigError naming the file).
    """
    from .io.fingerprint import fingerprint

    path = plan.archive or plan.pickle
    if path is None:
        return None
    if plan.download and not Path(path).exists():
        return str(config["dataset"]["sha256"]).lower()
    digest = fingerprint(path, cache)
    expected = config["dataset"]["sha256"]
    if expected and digest != str(expected).lower():
        fix = (
            "(altered since it was downloaded?); delete it to download it again"
            if plan.download
            else "(another file, or altered?); put the file the config names there, or correct dataset.sha256"
        )
        raise ConfigError(f"dataset.sha256: {path} has content sha256 {digest}, not {str(expected).lower()} {fix}")
    return digest


def _raw_has_context(root: str, tool: str, behavior: str) -> bool:
    trials = Path(root, f"ur5_{tool}").glob("*/trial-*")
    return any((trial / behavior).is_dir() for trial in trials)


# What each transfer step reads of the config: a step's jobs rerun when these parts change, and
# only then (an alignment job never sees the classifiers' settings).
_CLASSIFY_ONLY = ("transfer_rows", "augment_baselines", "augment_transfer")


def align_config(config: dict, names=None) -> dict:
    """The config an alignment job of the methods ``names`` (default: every configured one)
    reads: the protocol, the arithmetic and each method's own part (:func:`tooltransfer.methods.own_config`),
    so that a method's jobs rerun when its part changes, and only then."""
    from .methods import own_config

    names = list(config["methods"] if names is None else names)
    protocol = {k: v for k, v in config["protocol"].items() if k not in _CLASSIFY_ONLY}
    out = {"protocol": protocol, "methods": names, "arithmetic": config["arithmetic"]}
    for name in names:
        for key, part in own_config(config, name).items():
            out[key] = {**out[key], **part} if key in out else part
    return out


def _check_method_configs(config: dict) -> None:
    """Each configured shipped method's own checks of the config (KEMA: ``kema.k``), as ConfigError."""
    from . import methods

    for name in config["methods"]:
        if name in methods.BUILTIN:
            try:
                methods.BUILTIN[name].check_config(config)
            except ValueError as err:
                raise ConfigError(str(err)) from None


def check_methods(config: dict) -> list:
    """The configured methods' objects, in order; a method that is neither shipped nor a plug-in
    meeting the interface (:func:`tooltransfer.methods.resolve`) is refused in one line
    (ConfigError). Plug-ins are loaded and tried on a tiny problem here, before any training."""
    from . import methods

    try:
        methods.check_names(config["methods"], config.get("plugins"))
    except ValueError as err:
        raise ConfigError(str(err)) from None
    if all(m in methods.BUILTIN for m in config["methods"]):
        return [methods.BUILTIN[m] for m in config["methods"]]
    from .evaluation.params import ProtocolParams  # the protocol parameters a plug-in is tried with

    params = ProtocolParams.from_config(config)
    try:
        return methods.resolve(config["methods"], config["plugins"], params)
    except ValueError as err:
        raise ConfigError(str(err)) from None


def recognition_config(config: dict) -> dict:
    """The config a recognition job (Table I) reads (``tl.log_every``, logging only, left out)."""
    out = {k: config[k] for k in ("protocol", "mlp", "recognition", "arithmetic")}
    out["tl"] = {k: v for k, v in config["tl"].items() if k != "log_every"}
    return out


def classify_config(config: dict) -> dict:
    """The config a classification job (every classifier, condition and fusion rule) reads."""
    out = {
        "protocol": dict(config["protocol"]),
        "methods": list(config["methods"]),
        "classifiers": list(config["classifiers"]),
        "fusion": list(config["fusion"]),
        # the MLP classifiers compute on TL's device
        "tl": {"device": config["tl"]["device"]},
        "arithmetic": config["arithmetic"],
    }
    from .evaluation.classify import SECTIONS
    from .methods import BUILTIN

    # what the classification reads of a configured method's section (KEMA: its variants)
    for name in config["methods"]:
        m = BUILTIN.get(name)
        if m is not None and m.section_classify:
            out[m.section] = {k: config[m.section][k] for k in m.section_classify if k in config[m.section]}
    out.update({s: dict(config[s]) for s in SECTIONS})
    # a plug-in method's conditions come from its object: the classifiers load it too
    out.update({k: v for k, v in align_config(config).items() if k in ("plugins", "plugin_sha256", "method_params")})
    return out


_TASK_NEEDS = {
    "cross_tool": "two tools recorded in one behavior",
    "cross_behavior": "two behaviors recorded with one tool",
    "all_pairs": "two contexts",
}


def _tasks_without_projection(plan: Plan, tasks, config: dict):
    """(task, whether the configured contexts have a projection for it) for each transfer task
    that has none on the run's contexts."""
    tools, behaviors = config["contexts"]["tools"], config["contexts"]["behaviors"]
    for task in tasks:
        if task in _TASK_NEEDS and not plan.projections([task]):
            yield task, bool(vocabulary.projections(task, tools, behaviors))


def check_tasks(plan: Plan, tasks, config: dict) -> None:
    """Refuse a transfer task with no projection on the configured contexts (ConfigError naming
    ``tasks``)."""
    for task, configured in _tasks_without_projection(plan, tasks, config):
        if not configured:
            raise ConfigError(
                f"tasks: {task} has no projection on this run's contexts ({', '.join(plan.contexts)}): it "
                f"needs {_TASK_NEEDS[task]}; remove it from tasks or add contexts"
            )


def skipped_tasks(plan: Plan, tasks, config: dict) -> list[str]:
    """A note for each transfer task that the data leave without a projection although the
    configured contexts have one (a features file or recordings holding fewer contexts): the task
    is skipped, as the contexts are."""
    return [
        f"tooltransfer: note: task {task} is skipped: the data hold no projection for it (it needs "
        f"{_TASK_NEEDS[task]}; the run's contexts: {', '.join(plan.contexts)})"
        for task, configured in _tasks_without_projection(plan, tasks, config)
        if configured
    ]


def figures_plan(plan: Plan, config: dict) -> tuple[list, bool, list]:
    """The features figure's contexts, whether Fig. 2 is drawn, and a note for each figure skipped.

    The features figure shows one object's features as time bins (``features.time_bins``): it is
    skipped where its object is not in the run or a context's features are not time-binned (a
    features file with D = 1, or embeddings). Fig. 2 needs TL and its two contexts and modality
    in the run. (Configured contexts outside the run are left out, as before.)
    """
    fig = config["figures"]
    notes = []
    contexts = [c for c in fig["features_contexts"] if c in plan.contexts]
    bins = config["features"]["time_bins"]
    if contexts and fig["features_object"] not in plan.objects:
        notes.append(f"figures.features_object {fig['features_object']!r} is not one of this run's objects")
    for c in contexts:
        odd = {m: d for m, d in (plan.dims or {}).get(c, {}).items() if d % bins}
        if odd and not notes:
            m, d = next(iter(odd.items()))
            notes.append(f"{m} features of {c} have D = {d}, not time-binned in {bins} bins (features.time_bins)")
    if notes:
        notes = [f"tooltransfer: note: the features figure is skipped: {notes[0]}"]
        contexts = []
    illustrative = [fig["illustrative_source"], fig["illustrative_target"]]
    missing = [
        f"figures.{k} {v}"
        for k, v in zip(("illustrative_source", "illustrative_target"), illustrative)
        if v not in plan.contexts
    ]
    if fig["illustrative_modality"] not in plan.modalities:
        missing.append(f"figures.illustrative_modality {fig['illustrative_modality']}")
    has_fig2 = "tl" in config["methods"] and not missing
    if "tl" in config["methods"] and missing:
        notes.append(f"tooltransfer: note: Fig. 2 is skipped: {missing[0]} is not in this run")
    return contexts, has_fig2, notes


def curve_plan(plan: Plan, config: dict) -> tuple[list[tuple[str, str]], list[int]]:
    """The shared-object curve's projections and counts (config ``curve``).

    ``projections``: task names expand to that task's projections of the run's grid; a pair
    must be of two of the run's contexts. null: the Fig. 2 projection and the first
    cross-tool projection into its target, those of them that the run has. ``counts``: null
    is 1, 2, …, ``protocol.shared_objects``. ConfigError naming the key on a value the run
    cannot use.
    """
    curve = config["curve"]
    n_shared = config["protocol"]["shared_objects"]
    counts = list(curve["counts"] or range(1, n_shared + 1))
    too_many = [n for n in counts if n > n_shared]
    if too_many:
        raise ConfigError(f"curve.counts: {too_many} exceed protocol.shared_objects = {n_shared}")
    out = {}
    if curve["projections"] is None:
        fig = config["figures"]
        pair = (fig["illustrative_source"], fig["illustrative_target"])
        if all(c in plan.contexts for c in pair):
            out[pair] = None
        into = [p for p in plan.projections(["cross_tool"]) if p[1] == pair[1]]
        out.update(dict.fromkeys(into[:1]))
        return list(out), counts
    for i, item in enumerate(curve["projections"]):
        if isinstance(item, str):
            out.update(dict.fromkeys(plan.projections([item])))
            continue
        source, target = item
        missing = [c for c in (source, target) if c not in plan.contexts]
        if missing:
            raise ConfigError(f"curve.projections[{i}]: {missing[0]} is not one of the run's contexts")
        if source == target:
            raise ConfigError(f"curve.projections[{i}]: source and target are both {source}")
        out[(source, target)] = None
    return list(out), counts


#: groups derived from the run's contexts, and the kind of an explicit ``{target, sources}`` entry
DERIVED = ("same_tool", "same_behavior")
EXPLICIT = "explicit"


@dataclass(frozen=True)
class Group:
    """A target context and the source contexts it learns from."""

    kind: str  # same_tool | same_behavior | explicit
    target: str
    sources: tuple[str, ...]

    @property
    def id(self) -> str:
        return group_id(self.sources)


def plan_groups(contexts, multi_source: dict, settings, classifiers) -> tuple[list[Group], str | None]:
    """The groups of a run (config ``multi_source``), and a line saying why there are none.

    ``same_tool`` / ``same_behavior`` give, for each target of ``targets`` (null: every context
    of the run), the run's other contexts with the target's tool / behavior; one with fewer than
    two sources is left out (it is the single-source projection). Explicit entries are taken as
    they are. ConfigError naming the config key on a value the run cannot use.
    """
    contexts = list(contexts)
    if multi_source["classifier"] not in classifiers:
        raise ConfigError(
            f"multi_source.classifier: {multi_source['classifier']} is not one of classifiers {list(classifiers)}"
        )
    bad = [s for s in multi_source["settings"] if s not in settings]
    if bad:
        raise ConfigError(f"multi_source.settings: {bad[0]} is not one of settings {list(settings)}")
    targets = multi_source["targets"]
    for i, t in enumerate(targets or []):
        if t not in contexts:
            raise ConfigError(f"multi_source.targets[{i}]: {t} is not one of the run's contexts")
    targets = contexts if targets is None else list(targets)
    out, explicit = [], set()
    for i, entry in enumerate(multi_source["groups"]):
        if isinstance(entry, str):
            part = 0 if entry == "same_tool" else 1
            for t in targets:
                sources = tuple(
                    c for c in contexts if c != t and vocabulary.split_context(c)[part] == vocabulary.split_context(t)[part]
                )  # fmt: skip
                if len(sources) >= 2:
                    out.append(Group(entry, t, sources))
            continue
        where = f"multi_source.groups[{i}]"
        target, sources = entry["target"], tuple(entry["sources"])
        for name in (target, *sources):
            if name not in contexts:
                raise ConfigError(f"{where}: {name} is not one of the run's contexts")
        if target in sources or len(set(sources)) != len(sources):
            raise ConfigError(f"{where}: sources must be distinct contexts other than the target {target}")
        if target in explicit:
            raise ConfigError(f"{where}: a second explicit group for target {target}")
        explicit.add(target)
        out.append(Group(EXPLICIT, target, sources))
    note = None
    if not out:
        note = (
            f"multi_source: no target of this run has two or more sources under groups "
            f"{multi_source['groups']}; no multi-source jobs"
        )
    return out, note

# Shared parse-time logic: the resolved plan, paths and input functions.
import sys
from pathlib import Path

from tooltransfer import layout
from tooltransfer.multi_source import plan_groups
from tooltransfer.plan import align_config, classify_config, curve_plan, make_plan
from tooltransfer.splits import object_splits_used
from tooltransfer.provenance import config_name_from_paths, make_provenance

PLAN = make_plan(config)
CONTEXTS = PLAN.contexts
MODALITIES = PLAN.modalities
PROJECTIONS = PLAN.projections([t for t in config["tasks"] if t in layout.TASKS])
# The config parts the alignment and classification jobs read (their rerun triggers).
ALIGN_CONFIG = align_config(config)
CLASSIFY_CONFIG = classify_config(config)
# The shared-object curve: its projections, and its classification (one classifier, the
# default fusion rule).
CURVE_PROJECTIONS, CURVE_COUNTS = curve_plan(PLAN, config)
# Multi-source transfer: its groups by (kind, target), planned (and config multi_source
# checked) only with task multi_source.
MULTI_SOURCE_GROUPS = {}
if "multi_source" in config["tasks"]:
    _groups, _note = plan_groups(
        CONTEXTS, config["multi_source"], config["settings"], config["classifiers"]
    )
    MULTI_SOURCE_GROUPS = {(g.kind, g.target): g for g in _groups}
    if _note:
        print(_note, file=sys.stderr)
CURVE_CLASSIFY_CONFIG = dict(
    CLASSIFY_CONFIG,
    classifiers=[config["curve"]["classifier"]],
    fusion=["train_accuracy"],
)


wildcard_constraints:
    tool="[a-z]+-[a-z]+",
    behavior="[1-6]-[a-z-]+",
    setting="aug|noaug",
    n_shared="[0-9]+",
    source="[a-z]+-[a-z]+_[1-6]-[a-z-]+",
    target="[a-z]+-[a-z]+_[1-6]-[a-z-]+",
    group="same_tool|same_behavior|explicit",


def features_path(context):
    tool, behavior = layout.split_context(context)
    return f"results/features/{tool}/{behavior}.npz"


def feature_params(wildcards):
    """The recipe for one context: the defaults with that context's overrides."""
    params = {k: v for k, v in config["features"].items() if k != "overrides"}
    context = layout.context_id(wildcards.tool, wildcards.behavior)
    params.update(config["features"]["overrides"].get(context, {}))
    return params


def transfer_outputs():
    return [
        f"results/transfer/{setting}/{layout.projection_id(s, t)}.json"
        for setting in config["settings"]
        for s, t in PROJECTIONS
    ]


def curve_outputs():
    return [
        f"results/curve/transfer/{config['curve']['setting']}/{n}/{layout.projection_id(s, t)}.json"
        for n in CURVE_COUNTS
        for s, t in CURVE_PROJECTIONS
    ]


def multi_source_outputs():
    return [
        f"results/multi_source/{setting}/{kind}/{target}.json"
        for setting in config["multi_source"]["settings"]
        for kind, target in MULTI_SOURCE_GROUPS
    ]


def multi_source_group(wildcards):
    return MULTI_SOURCE_GROUPS[wildcards.group, wildcards.target]


def multi_source_features(wildcards):
    return [features_path(s) for s in multi_source_group(wildcards).sources]


def multi_source_single_outputs():
    """The single-source result files of every group's sources into its target."""
    out = {
        f"results/transfer/{setting}/{layout.projection_id(s, g.target)}.json": None
        for setting in config["multi_source"]["settings"]
        for g in MULTI_SOURCE_GROUPS.values()
        for s in g.sources
    }
    return list(out)


def multi_source_tables():
    """The multi-source table, where the task is on and the run has a group."""
    return rules.make_multi_source_table.output if MULTI_SOURCE_GROUPS else []


def context_files(root, tool, behavior):
    """Every audio/effort/force file of one context of a raw dataset at ``root``."""
    from tooltransfer.io.raw import scan_context

    files = scan_context(root, tool, behavior, PLAN.objects)
    return [str(p) for tf in files for p in (tf.audio, tf.effort, tf.force)]


PROVENANCE = make_provenance(
    config, config_name_from_paths(workflow.configfiles), config["dataset"]["source"]
)

# Released object splits that cannot serve this run's objects fall back to seeded ones; say so
# once here (each transfer job's log says it too).
_, SPLITS_NOTE = object_splits_used(
    config["protocol"]["object_splits"],
    PLAN.objects,
    config["protocol"]["shared_objects"],
    config["protocol"]["repeats"],
)
if SPLITS_NOTE:
    print(SPLITS_NOTE, file=sys.stderr)

# The figures' contexts that this run has (a reduced grid or a features file may lack some).
FEATURE_FIGURE_CONTEXTS = [
    c for c in config["figures"]["features_contexts"] if c in CONTEXTS
]
HAS_ILLUSTRATIVE = (
    "tl" in config["methods"]
    and config["figures"]["illustrative_source"] in CONTEXTS
    and config["figures"]["illustrative_target"] in CONTEXTS
    and config["figures"]["illustrative_modality"] in MODALITIES
)


def raw_context_files(wildcards):
    """The raw files of one context (for the simulator: the manifest of its tool)."""
    if PLAN.source == "simulated":
        return rules.simulate_tool.output[0].format(tool=wildcards.tool)
    return context_files(raw_root(), wildcards.tool, wildcards.behavior)


def raw_root():
    """The folder holding the raw layout (after unpacking, for an archive)."""
    return checkpoints.unpack_raw.get().output[0] if PLAN.archive else PLAN.raw_root


def archive_inputs(wildcards):
    """The run's input data: simulator manifests, a user's raw files, archive or pickle."""
    if PLAN.source == "simulated":
        return expand(rules.simulate_tool.output[0], tool=PLAN.tools)
    if PLAN.archive:
        return [PLAN.archive]
    if PLAN.pickle:
        return [PLAN.pickle]
    return [
        f
        for c in CONTEXTS
        for f in context_files(PLAN.raw_root, *layout.split_context(c))
    ]


def table_outputs(*names):
    """CSV, Markdown and LaTeX of each table, as report items."""
    return {
        f"{name}_{ext}": report(
            f"results/tables/{name}.{ext}",
            caption=f"../report/{name}.rst",
            category="Tables",
            labels={"table": name, "format": ext},
        )
        for name in names
        for ext in ("csv", "md", "tex")
    }

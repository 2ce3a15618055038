# Shared parse-time logic: the resolved plan, paths and input functions.
from pathlib import Path

from tooltransfer import layout
from tooltransfer.plan import make_plan
from tooltransfer.provenance import config_name_from_paths, make_provenance

PLAN = make_plan(config)
CONTEXTS = PLAN.contexts
MODALITIES = PLAN.modalities
PROJECTIONS = PLAN.projections(config["tasks"])


wildcard_constraints:
    tool="[a-z]+-[a-z]+",
    behavior="[1-6]-[a-z-]+",
    setting="aug|noaug",
    source="[a-z]+-[a-z]+_[1-6]-[a-z-]+",
    target="[a-z]+-[a-z]+_[1-6]-[a-z-]+",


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


def context_files(root, tool, behavior):
    """Every audio/effort/force file of one context of a raw dataset at ``root``."""
    from tooltransfer.io.raw import scan_context

    files = scan_context(root, tool, behavior, PLAN.objects)
    return [str(p) for tf in files for p in (tf.audio, tf.effort, tf.force)]


PROVENANCE = make_provenance(
    config, config_name_from_paths(workflow.configfiles), config["dataset"]["source"]
)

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
    """The folder holding the raw layout (after unpacking, for an archive), a plain string.

    (A checkpoint's output is an IOFile: handed on as a param it cannot be pickled for the job.)
    """
    return str(checkpoints.unpack_raw.get().output[0]) if PLAN.archive else PLAN.raw_root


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

# Shared parse-time logic: the resolved plan, paths and input functions.
from tooltransfer import layout
from tooltransfer.plan import make_plan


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


from tooltransfer.provenance import config_name_from_paths, make_provenance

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

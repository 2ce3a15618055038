# Featurization: raw recordings -> the paper's discretized features, one job per context.
# Every source converges on results/features/<tool>/<behavior>.npz.


def raw_context_files(wildcards):
    """The raw files of one context (for the simulator: the manifest of its tool)."""
    if PLAN.source == "simulated":
        return rules.simulate_tool.output[0].format(tool=wildcards.tool)
    return context_files(raw_root(), wildcards.tool, wildcards.behavior)


def raw_root():
    """The folder holding the raw layout (after unpacking, for an archive)."""
    return checkpoints.unpack_raw.get().output[0] if PLAN.archive else PLAN.raw_root


if PLAN.data_format == "raw":

    rule featurize:
        input:
            raw_context_files,
        output:
            "results/features/{tool}/{behavior}.npz",
        params:
            root=lambda wildcards: raw_root(),
            objects=PLAN.objects,
            modalities=MODALITIES,
            recipe=feature_params,
        log:
            "logs/featurize/{tool}/{behavior}.log",
        benchmark:
            "benchmarks/featurize/{tool}/{behavior}.tsv"
        threads: 1
        resources:
            mem_mb=2000,
            runtime=30,
        script:
            "../scripts/featurize.py"

else:

    rule import_features:
        input:
            PLAN.pickle,
        output:
            [features_path(c) for c in CONTEXTS],
        params:
            contexts=CONTEXTS,
            objects=PLAN.objects,
            modalities=MODALITIES,
        log:
            "logs/import_features/import_features.log",
        threads: 1
        resources:
            mem_mb=2000,
            runtime=10,
        script:
            "../scripts/import_features.py"


rule features:
    input:
        [features_path(c) for c in CONTEXTS],

# Table I: 15-object recognition per context (5-fold CV over trials, MLP, fused modalities),
# and per tool the fusion over all behaviors. Resources: docs/performance.md.


rule recognize_context:
    input:
        features="results/features/{tool}/{behavior}.npz",
    output:
        json="results/recognition/{tool}/{behavior}.json",
        folds="results/recognition/{tool}/{behavior}.folds.npz",
    log:
        "logs/recognize_context/{tool}/{behavior}.log",
    benchmark:
        "benchmarks/recognize_context/{tool}/{behavior}.tsv"
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["resources"]["threads"]
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        config=lambda wildcards: RECOGNITION_CONFIG,
        modalities=MODALITIES,
        dataset_source=PLAN.source,
    script:
        "../scripts/recognize_context.py"


rule recognize_all_behaviors:
    input:
        folds=lambda wildcards: [
            f"results/recognition/{wildcards.tool}/{b}.folds.npz"
            for b in PLAN.behaviors
            if vocabulary.context_id(wildcards.tool, b) in CONTEXTS
        ],
    output:
        json="results/recognition/all_behaviors/{tool}.json",
    log:
        "logs/recognize_all_behaviors/{tool}.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        objects=PLAN.objects,
        dataset_source=PLAN.source,
    script:
        "../scripts/recognize_all_behaviors.py"


RECOGNITION_CONTEXTS = [
    "results/recognition/{}/{}.json".format(*vocabulary.split_context(c))
    for c in CONTEXTS
]
RECOGNITION_TOOLS = expand(
    "results/recognition/all_behaviors/{tool}.json", tool=PLAN.tools
)


rule recognition:
    input:
        RECOGNITION_CONTEXTS,
        RECOGNITION_TOOLS,

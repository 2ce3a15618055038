# Transfer: one job per projection and setting, all repeats × modalities × methods ×
# classifiers of that projection inside (the TL encoders of the job train as one stack).
# Resources measured at paper scale (config/paper.yaml data, 30 encoders per stack, one CPU
# thread): 979 MB peak RSS; TL about 1.6 s per epoch, so about 14 min per job at 500 epochs
# (runtime asks for about 3 times that, for slower cluster CPUs).


rule transfer_projection:
    input:
        source=lambda wildcards: features_path(wildcards.source),
        target=lambda wildcards: features_path(wildcards.target),
    output:
        "results/transfer/{setting}/{source}__{target}.json",
    log:
        "logs/transfer_projection/{setting}/{source}__{target}.log",
    benchmark:
        "benchmarks/transfer_projection/{setting}/{source}__{target}.tsv"
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["resources"]["threads"]
    resources:
        mem_mb=2000,
        runtime=45,
        gpu=config["resources"]["gpu"],
    params:
        config=lambda wildcards: {
            k: config[k]
            for k in ("protocol", "tl", "kema", "mlp", "svm", "methods", "classifiers")
        },
        modalities=MODALITIES,
        source=PLAN.source,
    script:
        "../scripts/transfer_projection.py"


rule illustrative_latents:
    input:
        source=features_path(config["figures"]["illustrative_source"]),
        target=features_path(config["figures"]["illustrative_target"]),
    output:
        "results/transfer/{setting}/illustrative.npz",
    log:
        "logs/illustrative_latents/{setting}.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["resources"]["threads"]
    resources:
        mem_mb=2000,
        runtime=30,
        gpu=config["resources"]["gpu"],
    params:
        config=lambda wildcards: {
            k: config[k] for k in ("protocol", "tl", "kema", "mlp", "svm")
        },
        figure=config["figures"],
    script:
        "../scripts/illustrative_latents.py"


rule transfer:
    input:
        transfer_outputs(),

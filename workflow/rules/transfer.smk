# Transfer, split at the latent rows: per projection, one alignment job trains the TL encoders
# (all repeats × modalities of a setting as one stack) and runs KEMA, setting after setting, and
# writes the projected rows the classifiers need (results/latent/{setting}/); per projection,
# one classification job reads them (every setting) with the features (for the baselines), fits
# every classifier of every condition and fuses the modalities. Classifier and fusion settings
# are parameters of the classification rule only, so changing them reruns no alignment.
# One job per projection, not per projection and setting: each job start imports torch and
# loads both contexts (about 2 s, a fifth of a default-run alignment; docs/performance.md).
# mem_mb and runtime are sized from a paper-size projection job (docs/performance.md): its
# alignment peaked at 1.45 GB and took 5.7 min with the exact early exit (about 21 min of
# full training without it), its classification 304 MB and 35 s, on one thread of an AMD EPYC
# (AVX-512, no AMX; fp32); runtime with a margin for slower cluster CPUs and data on which
# the exit skips nothing.


rule align_projection:
    input:
        source_features=lambda wildcards: features_path(wildcards.source),
        target_features=lambda wildcards: features_path(wildcards.target),
    output:
        latent=expand(
            "results/latent/{setting}/{{source}}__{{target}}.npz",
            setting=config["settings"],
        ),
    log:
        "logs/align_projection/{source}__{target}.log",
    benchmark:
        "benchmarks/align_projection/{source}__{target}.tsv"
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["resources"]["threads"]
    resources:
        mem_mb=2000,
        runtime=70,
        gpu=config["resources"]["gpu"],
        log_every=config["tl"]["log_every"],  # logging only: no rerun trigger
    params:
        config=lambda wildcards: ALIGN_CONFIG,
        settings=config["settings"],
        modalities=MODALITIES,
    script:
        "../scripts/align_projection.py"


rule classify_projection:
    input:
        latent=expand(
            "results/latent/{setting}/{{source}}__{{target}}.npz",
            setting=config["settings"],
        ),
        source_features=lambda wildcards: features_path(wildcards.source),
        target_features=lambda wildcards: features_path(wildcards.target),
    output:
        transfer=expand(
            "results/transfer/{setting}/{{source}}__{{target}}.json",
            setting=config["settings"],
        ),
    log:
        "logs/classify_projection/{source}__{target}.log",
    benchmark:
        "benchmarks/classify_projection/{source}__{target}.tsv"
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["resources"]["threads"]
    resources:
        mem_mb=1000,
        runtime=10,
        gpu=config["resources"]["gpu"],
    params:
        config=lambda wildcards: CLASSIFY_CONFIG,
        settings=config["settings"],
        modalities=MODALITIES,
        dataset_source=PLAN.source,
    script:
        "../scripts/classify_projection.py"


rule illustrative_latents:
    input:
        source_features=features_path(config["figures"]["illustrative_source"]),
        target_features=features_path(config["figures"]["illustrative_target"]),
    output:
        illustrative="results/transfer/{setting}/illustrative.npz",
    log:
        "logs/illustrative_latents/{setting}.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["resources"]["threads"]
    resources:
        mem_mb=2000,
        runtime=30,
        gpu=config["resources"]["gpu"],
        log_every=config["tl"]["log_every"],  # logging only: no rerun trigger
    params:
        config=lambda wildcards: ALIGN_CONFIG,
        figure=config["figures"],
    script:
        "../scripts/illustrative_latents.py"


rule transfer:
    input:
        transfer_results,

# The shared-object curve (`snakemake --cores 2 curve`, not part of `all`): config `curve`.
# For each of its projections and counts n, an alignment that sees only the first n shared
# objects of each repeat, the classification of every condition, then one CSV and one figure.


rule align_curve:
    input:
        source_features=lambda wildcards: features_path(wildcards.source),
        target_features=lambda wildcards: features_path(wildcards.target),
    output:
        latent=["results/curve/latent/{setting}/{n_shared}/{source}__{target}.npz"],
    log:
        "logs/align_curve/{setting}/{n_shared}/{source}__{target}.log",
    benchmark:
        "benchmarks/align_curve/{setting}/{n_shared}/{source}__{target}.tsv"
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["resources"]["threads"]
    resources:
        mem_mb=2000,
        runtime=45,
        gpu=config["resources"]["gpu"],
        log_every=config["tl"]["log_every"],  # logging only: no rerun trigger
    params:
        config=lambda wildcards: ALIGN_CONFIG,
        modalities=MODALITIES,
    script:
        "../scripts/align_curve.py"


rule classify_curve:
    input:
        latent=["results/curve/latent/{setting}/{n_shared}/{source}__{target}.npz"],
        source_features=lambda wildcards: features_path(wildcards.source),
        target_features=lambda wildcards: features_path(wildcards.target),
    output:
        transfer=["results/curve/transfer/{setting}/{n_shared}/{source}__{target}.json"],
    log:
        "logs/classify_curve/{setting}/{n_shared}/{source}__{target}.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["resources"]["threads"]
    resources:
        mem_mb=2000,
        runtime=30,
        gpu=config["resources"]["gpu"],
    params:
        config=lambda wildcards: CURVE_CLASSIFY_CONFIG,
        modalities=MODALITIES,
        dataset_source=PLAN.source,
    script:
        "../scripts/classify_projection.py"


rule make_curve:
    input:
        curve=curve_outputs(),
    output:
        csv="results/tables/curve.csv",
        png=report(
            "results/figures/curve.png",
            caption="../report/curve.rst",
            category="Figures",
            labels={"figure": "shared-object curve"},
        ),
        pdf="results/figures/curve.pdf",
    log:
        "logs/make_curve/make_curve.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        provenance=PROVENANCE,
    script:
        "../scripts/make_curve.py"


rule curve:
    input:
        rules.make_curve.output,

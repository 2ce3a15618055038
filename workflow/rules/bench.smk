# Throughput benchmark (not part of `all`): `snakemake --cores 2 bench`.


rule benchmark:
    output:
        result="results/benchmarks/tl_throughput.json",
    log:
        "logs/benchmark/tl_throughput.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: config["bench"]["threads"]
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        n_encoders=config["bench"]["n_encoders"],
        device=config["tl"]["device"],
        precision=config["tl"]["precision"],
    script:
        "../scripts/benchmark.py"


rule benchmark_early_exit:
    input:
        source=lambda wildcards: bench_context_features("source"),
        target=lambda wildcards: bench_context_features("target"),
    output:
        result="results/benchmarks/early_exit.json",
    log:
        "logs/benchmark/early_exit.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: max(config["bench"]["early_exit"]["threads"])
    resources:
        mem_mb=4000,
        runtime=240,
    params:
        bench=config["bench"]["early_exit"],
        config=lambda wildcards: {k: config[k] for k in ("protocol", "tl")},
        modalities=MODALITIES,
    script:
        "../scripts/benchmark_early_exit.py"


rule bench:
    input:
        rules.benchmark.output,
        rules.benchmark_early_exit.output,

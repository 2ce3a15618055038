# Throughput benchmark (not part of `all`): `snakemake --cores 2 bench`.


rule benchmark:
    output:
        "results/benchmarks/tl_throughput.json",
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
    script:
        "../scripts/benchmark.py"


rule bench:
    input:
        rules.benchmark.output,

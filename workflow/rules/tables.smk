# Tables I–III, the ablations and the AΔ matrix, aggregated from the per-context and
# per-projection result files.


rule make_table1:
    input:
        recognition=RECOGNITION_CONTEXTS,
        all_behaviors=RECOGNITION_TOOLS,
    output:
        **table_outputs("table1_recognition"),
    log:
        "logs/make_table1/make_table1.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        provenance=PROVENANCE,
    script:
        "../scripts/make_table1.py"


rule make_transfer_tables:
    input:
        transfer_outputs(),
    output:
        **table_outputs("table2_transfer", "table3_delta", "ablations", "fusion"),
        delta=report(
            "results/tables/delta_matrix.csv",
            caption="../report/delta_matrix.rst",
            category="Tables",
            labels={"table": "delta_matrix", "format": "csv"},
        ),
    log:
        "logs/make_transfer_tables/make_transfer_tables.log",
    benchmark:
        "benchmarks/make_transfer_tables/make_transfer_tables.tsv"
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    params:
        contexts=CONTEXTS,
        provenance=PROVENANCE,
        std_ddof=config["tables"]["std_ddof"],
    script:
        "../scripts/make_transfer_tables.py"


rule table1:
    input:
        rules.make_table1.output,


rule tables:
    input:
        rules.make_table1.output,
        rules.make_transfer_tables.output,

# Tables I–III, the ablations and the AΔ matrix, aggregated from the per-projection files.

TABLES = ["table1_recognition", "table2_transfer", "table3_delta", "ablations"]


rule make_tables:
    input:
        transfer=transfer_outputs(),
        recognition=RECOGNITION_CONTEXTS,
        all_behaviors=RECOGNITION_TOOLS,
    output:
        **{
            f"{name}_{ext}": report(
                f"results/tables/{name}.{ext}",
                caption=f"../report/{name}.rst",
                category="Tables",
                labels={"table": name, "format": ext},
            )
            for name in TABLES
            for ext in ("csv", "md", "tex")
        },
        delta=report(
            "results/tables/delta_matrix.csv",
            caption="../report/delta_matrix.rst",
            category="Tables",
            labels={"table": "delta_matrix", "format": "csv"},
        ),
    log:
        "logs/make_tables/make_tables.log",
    benchmark:
        "benchmarks/make_tables/make_tables.tsv"
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    params:
        contexts=CONTEXTS,
        provenance=PROVENANCE,
    script:
        "../scripts/make_tables.py"


rule tables:
    input:
        rules.make_tables.output,

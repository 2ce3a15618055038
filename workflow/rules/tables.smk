# Tables I–III, the ablations, the fusion table and the AΔ matrix: Table I from the
# per-context recognition files, the others from the transfer summary (one tidy CSV of every
# projection's records, written once by summarize_transfer).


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


rule summarize_transfer:
    input:
        transfer=transfer_results,
    output:
        summary=report(
            "results/tables/transfer_summary.csv",
            caption="../report/transfer_summary.rst",
            category="Tables",
            labels={"table": "transfer_summary", "format": "csv"},
        ),
    log:
        "logs/summarize_transfer/summarize_transfer.log",
    benchmark:
        "benchmarks/summarize_transfer/summarize_transfer.tsv"
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    params:
        provenance=PROVENANCE,
    script:
        "../scripts/summarize_transfer.py"


rule make_transfer_tables:
    input:
        summary=rules.summarize_transfer.output.summary,
    output:
        **table_outputs("table2_transfer", "table3_delta", "ablations", "fusion"),
        **(
            {
                "delta_matrix_methods": expand(
                    "results/tables/delta_matrix_{method}.csv", method=OTHER_METHODS
                )
            }
            if OTHER_METHODS
            else {}
        ),
        delta_matrix_csv=report(
            "results/tables/delta_matrix.csv",
            caption="../report/delta_matrix.rst",
            category="Tables",
            labels={"table": "delta_matrix", "format": "csv"},
        ),
        # one AΔ matrix per method beyond the paper's (none by default)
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
        n_novel=len(PLAN.objects) - config["protocol"]["shared_objects"],
        chance_alpha=config["tables"]["chance_alpha"],
        methods=config["methods"],
        labels=METHOD_LABELS,
    script:
        "../scripts/make_transfer_tables.py"


rule table1:
    input:
        rules.make_table1.output,


rule tables:
    input:
        rules.make_table1.output,
        rules.summarize_transfer.output,
        rules.make_transfer_tables.output,

# The reproducibility archive and the HTML report.


def archive_inputs(wildcards):
    """The run's input data: simulator manifests, a user's raw files, archive or pickle."""
    if PLAN.source == "simulated":
        return expand(rules.simulate_tool.output[0], tool=PLAN.tools)
    if PLAN.archive:
        return [PLAN.archive]
    if PLAN.pickle:
        return [PLAN.pickle]
    return [f for c in CONTEXTS for f in context_files(PLAN.raw_root, *layout.split_context(c))]


rule make_archive:
    input:
        results=[
            *rules.tables.input,
            *rules.figures.input,
            *RECOGNITION_CONTEXTS,
            *RECOGNITION_TOOLS,
            *transfer_outputs(),
        ],
        data=archive_inputs,
    output:
        f"results/archive-{PROVENANCE['config_sha256']}.tar.gz",
    params:
        config=config,
        provenance=PROVENANCE,
        repo=workflow.basedir,
    log:
        "logs/make_archive/make_archive.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    script:
        "../scripts/make_archive.py"


rule archive:
    input:
        rules.make_archive.output,


# `snakemake report` = `snakemake --report results/report.html` once the results exist.
rule report:
    input:
        rules.tables.input,
        rules.figures.input,
    output:
        "results/report.html",
    params:
        configfiles=" ".join(str(f) for f in workflow.configfiles),
        snakefile=workflow.main_snakefile,
    log:
        "logs/report/report.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    shell:
        "snakemake --snakefile {params.snakefile} --configfile {params.configfiles} "
        "--nolock --report {output} > {log} 2>&1"

# Fig. 2 (illustrative projection), Fig. 3 (context map) and the features figure.


rule fig2_illustrative:
    input:
        illustrative="results/transfer/aug/illustrative.npz",
    output:
        png=report(
            "results/figures/fig2_illustrative.png",
            caption="../report/fig2_illustrative.rst",
            category="Figures",
            labels={"figure": "Fig. 2"},
        ),
        pdf="results/figures/fig2_illustrative.pdf",
    log:
        "logs/fig2_illustrative/fig2_illustrative.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        n_objects=config["figures"]["illustrative_objects"],
        provenance=PROVENANCE,
    script:
        "../scripts/fig2_illustrative.py"


rule fig3_context_map:
    input:
        summary=rules.summarize_transfer.output.summary,
    output:
        png=report(
            "results/figures/fig3_context_map.png",
            caption="../report/fig3_context_map.rst",
            category="Figures",
            labels={"figure": "Fig. 3"},
        ),
        pdf="results/figures/fig3_context_map.pdf",
    log:
        "logs/fig3_context_map/fig3_context_map.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        contexts=CONTEXTS,
        provenance=PROVENANCE,
    script:
        "../scripts/fig3_context_map.py"


rule fig3_context_map_method:
    # Fig. 3 of a method beyond the paper's (config methods)
    input:
        summary=rules.summarize_transfer.output.summary,
    output:
        png=report(
            "results/figures/fig3_context_map_{method}.png",
            caption="../report/fig3_context_map_method.rst",
            category="Figures",
            labels={"figure": "Fig. 3 ({method})"},
        ),
        pdf="results/figures/fig3_context_map_{method}.pdf",
    log:
        "logs/fig3_context_map/fig3_context_map_{method}.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        contexts=CONTEXTS,
        provenance=PROVENANCE,
        labels=METHOD_LABELS,
    script:
        "../scripts/fig3_context_map.py"


rule features_figure:
    input:
        features=[features_path(c) for c in FEATURE_FIGURE_CONTEXTS],
    output:
        png=report(
            "results/figures/features.png",
            caption="../report/features.rst",
            category="Figures",
            labels={"figure": "features"},
        ),
        pdf="results/figures/features.pdf",
    log:
        "logs/features_figure/features_figure.log",
    conda:
        "../../envs/tooltransfer.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        contexts=FEATURE_FIGURE_CONTEXTS,
        object_name=config["figures"]["features_object"],
        provenance=PROVENANCE,
    script:
        "../scripts/features_figure.py"


rule figures:
    input:
        rules.fig3_context_map.output,
        expand(
            "results/figures/fig3_context_map_{method}.{ext}",
            method=OTHER_METHODS,
            ext=("png", "pdf"),
        ),
        rules.fig2_illustrative.output if HAS_ILLUSTRATIVE else [],
        rules.features_figure.output if FEATURE_FIGURE_CONTEXTS else [],

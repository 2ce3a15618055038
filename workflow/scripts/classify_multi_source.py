"""Snakemake script of rule classify_multi_source."""

from tooltransfer import steps
from tooltransfer.runlog import run_step

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    steps.classify_multi_source,
    latent=list(s.input.latent),
    source_features=list(s.input.source_features),
    target_features=s.input.target_features,
    sources=s.params.sources,
    target=s.wildcards.target,
    group=s.wildcards.group,
    settings=s.params.settings,
    config=s.params.config,
    modalities=s.params.modalities,
    dataset_source=s.params.dataset_source,
    results=list(s.output.results),
    threads=s.threads,
)

"""Snakemake script of rule align_multi_source."""

from tooltransfer import steps
from tooltransfer.runlog import run_step

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    steps.align_multi_source,
    source_features=list(s.input.source_features),
    target_features=s.input.target_features,
    sources=s.params.sources,
    target=s.wildcards.target,
    group=s.wildcards.group,
    setting=s.wildcards.setting,
    config=s.params.config,
    modalities=s.params.modalities,
    latent=s.output.latent,
    threads=s.threads,
)

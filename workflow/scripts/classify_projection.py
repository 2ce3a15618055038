"""Snakemake script of rule classify_projection."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import classify

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    classify,
    list(s.input.latent),
    s.input.source,
    s.input.target,
    s.wildcards.source,
    s.wildcards.target,
    s.params.settings,
    s.params.config,
    s.params.modalities,
    s.params.source,
    list(s.output),
    s.threads,
)

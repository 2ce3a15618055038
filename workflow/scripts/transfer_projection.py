"""Snakemake script of rule transfer_projection."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import transfer

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    transfer,
    s.input.source,
    s.input.target,
    s.wildcards.source,
    s.wildcards.target,
    s.wildcards.setting,
    s.params.config,
    s.params.modalities,
    s.params.source,
    s.output[0],
    s.threads,
)

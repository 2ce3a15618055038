"""Snakemake script of rule illustrative_latents."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import illustrative

s = snakemake  # noqa: F821
run_step(
    s.log[0], illustrative, s.input.source, s.input.target, s.params.figure, s.params.config, s.output[0], s.threads
)

"""Snakemake script of rule align_curve."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import align

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    align,
    s.input.source,
    s.input.target,
    s.wildcards.source,
    s.wildcards.target,
    s.wildcards.setting,
    s.params.config,
    s.params.modalities,
    s.output[0],
    s.threads,
    n_shared=int(s.wildcards.n_shared),
)

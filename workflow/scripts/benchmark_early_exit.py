"""Snakemake script of rule benchmark_early_exit."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import benchmark_early_exit

s = snakemake  # noqa: F821
run_step(s.log[0], benchmark_early_exit, s.input.source, s.input.target, s.params.bench,
         s.params.config, s.params.modalities, s.output[0])

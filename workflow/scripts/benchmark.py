"""Snakemake script of rule benchmark."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import benchmark

s = snakemake  # noqa: F821
run_step(s.log[0], benchmark, s.params.n_encoders, s.threads, s.output[0])

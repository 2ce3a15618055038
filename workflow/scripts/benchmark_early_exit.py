"""Snakemake script of rule benchmark_early_exit."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.benchmark_early_exit)  # noqa: F821

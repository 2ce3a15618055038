"""Snakemake script of rule benchmark."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.benchmark)  # noqa: F821

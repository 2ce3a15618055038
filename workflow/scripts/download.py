"""Snakemake script of rule download."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.download)  # noqa: F821

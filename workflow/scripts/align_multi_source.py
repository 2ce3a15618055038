"""Snakemake script of rule align_multi_source."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.align_multi_source)  # noqa: F821

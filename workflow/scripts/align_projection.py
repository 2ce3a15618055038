"""Snakemake script of rule align_projection."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.align)  # noqa: F821

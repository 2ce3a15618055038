"""Snakemake script of rule fig2_illustrative."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.fig2_illustrative)  # noqa: F821

"""Snakemake script of rule fig3_context_map."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.fig3_context_map)  # noqa: F821

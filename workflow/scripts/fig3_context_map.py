"""Snakemake script of rule fig3_context_map."""

from tooltransfer.smk import run_step
from tooltransfer.steps import figures

run_step(snakemake, figures.fig3_context_map)  # noqa: F821

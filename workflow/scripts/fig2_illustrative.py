"""Snakemake script of rule fig2_illustrative."""

from tooltransfer.smk import run_step
from tooltransfer.steps import figures

run_step(snakemake, figures.fig2_illustrative)  # noqa: F821

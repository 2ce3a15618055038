"""Snakemake script of rule features_figure."""

from tooltransfer.smk import run_step
from tooltransfer.steps import figures

run_step(snakemake, figures.features_figure)  # noqa: F821

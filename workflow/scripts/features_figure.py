"""Snakemake script of rule features_figure."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.features_figure)  # noqa: F821

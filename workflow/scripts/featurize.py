"""Snakemake script of rule featurize."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.featurize)  # noqa: F821

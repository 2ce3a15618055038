"""Snakemake script of rule import_features."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.import_features)  # noqa: F821

"""Snakemake script of rule classify_projection."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.classify)  # noqa: F821

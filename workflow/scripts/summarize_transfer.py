"""Snakemake script of rule summarize_transfer."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.summarize_transfer)  # noqa: F821

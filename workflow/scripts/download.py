"""Snakemake script of rule download."""

from tooltransfer.smk import run_step
from tooltransfer.steps import data

run_step(snakemake, data.download)  # noqa: F821

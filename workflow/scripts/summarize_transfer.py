"""Snakemake script of rule summarize_transfer."""

from tooltransfer.smk import run_step
from tooltransfer.steps import tables

run_step(snakemake, tables.summarize_transfer)  # noqa: F821

"""Snakemake script of rule make_transfer_tables."""

from tooltransfer.smk import run_step
from tooltransfer.steps import tables

run_step(snakemake, tables.make_transfer_tables)  # noqa: F821

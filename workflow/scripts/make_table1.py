"""Snakemake script of rule make_table1."""

from tooltransfer.smk import run_step
from tooltransfer.steps import tables

run_step(snakemake, tables.make_table1)  # noqa: F821

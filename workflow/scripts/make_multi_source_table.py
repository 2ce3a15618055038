"""Snakemake script of rule make_multi_source_table."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.make_multi_source_table)  # noqa: F821

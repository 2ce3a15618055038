"""Snakemake script of rule make_multi_source_table."""

from tooltransfer.smk import run_step
from tooltransfer.steps import multi_source

run_step(snakemake, multi_source.make_multi_source_table)  # noqa: F821

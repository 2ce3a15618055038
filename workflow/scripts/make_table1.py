"""Snakemake script of rule make_table1."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.make_table1)  # noqa: F821

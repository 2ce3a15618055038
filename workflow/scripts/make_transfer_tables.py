"""Snakemake script of rule make_transfer_tables."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.make_transfer_tables)  # noqa: F821

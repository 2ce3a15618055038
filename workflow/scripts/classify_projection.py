"""Snakemake script of rule classify_projection."""

from tooltransfer.smk import run_step
from tooltransfer.steps import transfer

run_step(snakemake, transfer.classify)  # noqa: F821

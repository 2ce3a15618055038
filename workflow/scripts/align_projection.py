"""Snakemake script of rule align_projection."""

from tooltransfer.smk import run_step
from tooltransfer.steps import transfer

run_step(snakemake, transfer.align)  # noqa: F821

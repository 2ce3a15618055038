"""Snakemake script of checkpoint unpack_raw."""

from tooltransfer.smk import run_step
from tooltransfer.steps import data

run_step(snakemake, data.unpack_raw)  # noqa: F821

"""Snakemake script of checkpoint unpack_raw."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.unpack_raw)  # noqa: F821

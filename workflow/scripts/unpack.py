"""Snakemake script of checkpoint unpack_raw."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import unpack_archive

run_step(snakemake.log[0], unpack_archive, snakemake.input[0], snakemake.output[0])  # noqa: F821

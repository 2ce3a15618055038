"""Snakemake script of rule align_multi_source."""

from tooltransfer.smk import run_step
from tooltransfer.steps import multi_source

run_step(snakemake, multi_source.align_multi_source)  # noqa: F821

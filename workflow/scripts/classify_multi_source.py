"""Snakemake script of rule classify_multi_source."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.classify_multi_source)  # noqa: F821

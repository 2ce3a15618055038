"""Snakemake script of rule make_archive."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.make_archive)  # noqa: F821

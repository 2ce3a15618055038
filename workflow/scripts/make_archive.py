"""Snakemake script of rule make_archive."""

from tooltransfer.smk import run_step
from tooltransfer.steps import archive

run_step(snakemake, archive.make_archive)  # noqa: F821

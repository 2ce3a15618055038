"""Snakemake script of rule make_curve."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.make_curve)  # noqa: F821

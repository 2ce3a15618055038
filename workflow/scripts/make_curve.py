"""Snakemake script of rule make_curve."""

from tooltransfer.smk import run_step
from tooltransfer.steps import curve

run_step(snakemake, curve.make_curve)  # noqa: F821

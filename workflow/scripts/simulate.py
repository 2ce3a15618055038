"""Snakemake script of rule simulate_tool."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.simulate_tool)  # noqa: F821

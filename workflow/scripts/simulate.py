"""Snakemake script of rule simulate_tool."""

from tooltransfer.smk import run_step
from tooltransfer.steps import data

run_step(snakemake, data.simulate_tool)  # noqa: F821

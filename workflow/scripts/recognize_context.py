"""Snakemake script of rule recognize_context."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.recognize_context)  # noqa: F821

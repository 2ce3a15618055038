"""Snakemake script of rule recognize_all_behaviors."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.recognize_all_behaviors)  # noqa: F821

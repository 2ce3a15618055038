"""Snakemake script of rule illustrative_latents."""

from tooltransfer import steps
from tooltransfer.smk import run_step

run_step(snakemake, steps.illustrative_latents)  # noqa: F821

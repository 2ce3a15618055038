"""Snakemake script of rule illustrative_latents."""

from tooltransfer.smk import run_step
from tooltransfer.steps import transfer

run_step(snakemake, transfer.illustrative_latents)  # noqa: F821

"""Snakemake script of rule featurize."""

from tooltransfer.smk import run_step
from tooltransfer.steps import features

run_step(snakemake, features.featurize)  # noqa: F821

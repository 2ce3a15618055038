"""Snakemake script of rule import_features."""

from tooltransfer.smk import run_step
from tooltransfer.steps import features

run_step(snakemake, features.import_features)  # noqa: F821

"""Snakemake script of rule import_features."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import import_features

p = snakemake.params  # noqa: F821
run_step(snakemake.log[0], import_features, snakemake.input[0], p.contexts, p.objects,  # noqa: F821
         p.modalities, p.folds, list(snakemake.output))  # noqa: F821

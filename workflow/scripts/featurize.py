"""Snakemake script of rule featurize."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import featurize_context

p, w = snakemake.params, snakemake.wildcards  # noqa: F821
run_step(snakemake.log[0], featurize_context, p.root, w.tool, w.behavior, p.objects,  # noqa: F821
         p.modalities, p.recipe, snakemake.output[0], min_seconds=p.min_seconds)  # noqa: F821

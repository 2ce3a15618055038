"""Snakemake script of rule download."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import download_dataset

run_step(
    snakemake.log[0],
    download_dataset,
    snakemake.params.url,
    snakemake.params.sha256,  # noqa: F821
    snakemake.output[0],
)  # noqa: F821

"""Snakemake script of rule make_archive."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import archive

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    archive,
    list(s.input.results),
    list(s.input.data),
    s.params.config,
    s.params.provenance,
    s.params.repo,
    s.output[0],
)

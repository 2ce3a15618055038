"""Snakemake script of rule fig2_illustrative."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import make_fig2

s = snakemake  # noqa: F821
run_step(s.log[0], make_fig2, s.input[0], s.params.provenance, s.params.stem, s.params.n_objects)

"""Snakemake script of rule fig3_context_map."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import make_fig3

s = snakemake  # noqa: F821
run_step(s.log[0], make_fig3, s.input[0], s.params.contexts, s.params.provenance, s.params.stem)

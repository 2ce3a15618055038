"""Snakemake script of rule make_tables."""

from pathlib import Path

from tooltransfer.runlog import run_step
from tooltransfer.steps import make_tables

s = snakemake  # noqa: F821
run_step(s.log[0], make_tables, list(s.input.transfer), list(s.input.recognition), list(s.input.all_behaviors),
         s.params.contexts, s.params.provenance, Path(s.output.delta).parent)

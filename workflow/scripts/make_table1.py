"""Snakemake script of rule make_table1."""

from pathlib import Path

from tooltransfer.runlog import run_step
from tooltransfer.steps import make_table1

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    make_table1,
    list(s.input.recognition),
    list(s.input.all_behaviors),
    s.params.provenance,
    Path(s.output[0]).parent,
)

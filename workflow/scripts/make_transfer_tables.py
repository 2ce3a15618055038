"""Snakemake script of rule make_transfer_tables."""

from pathlib import Path

from tooltransfer.runlog import run_step
from tooltransfer.steps import make_transfer_tables

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    make_transfer_tables,
    list(s.input),
    s.params.contexts,
    s.params.provenance,
    Path(s.output.delta).parent,
    std_ddof=s.params.std_ddof,
)

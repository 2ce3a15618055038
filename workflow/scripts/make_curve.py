"""Snakemake script of rule make_curve."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import make_curve

s = snakemake  # noqa: F821
run_step(s.log[0], make_curve, list(s.input), s.params.provenance, s.output.csv, s.params.stem)

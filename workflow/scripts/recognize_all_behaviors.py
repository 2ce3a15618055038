"""Snakemake script of rule recognize_all_behaviors."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import recognize_tool

s = snakemake  # noqa: F821
run_step(s.log[0], recognize_tool, list(s.input), s.wildcards.tool, s.params.objects, s.params.source, s.output[0])

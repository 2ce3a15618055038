"""Snakemake script of rule recognize_context."""

from tooltransfer.layout import context_id
from tooltransfer.runlog import run_step
from tooltransfer.steps import recognize

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    recognize,
    s.input[0],
    context_id(s.wildcards.tool, s.wildcards.behavior),
    s.params.config,
    s.params.modalities,
    s.params.source,
    s.output.json,
    s.output.folds,
    s.threads,
)

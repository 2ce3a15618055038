"""Snakemake script of rule simulate_<tool>."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import simulate_tool

p = snakemake.params  # noqa: F821
run_step(
    snakemake.log[0],
    simulate_tool,
    p.root,
    snakemake.wildcards.tool,
    p.behaviors,  # noqa: F821
    p.objects,
    p.trials,
    p.seed,
    p.length_scale,
    snakemake.output[0],
)  # noqa: F821

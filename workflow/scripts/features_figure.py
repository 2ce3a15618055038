"""Snakemake script of rule features_figure."""

from tooltransfer.runlog import run_step
from tooltransfer.steps import make_features_figure

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    make_features_figure,
    list(s.input),
    s.params.contexts,
    s.params.object,
    s.params.provenance,
    s.params.stem,
)

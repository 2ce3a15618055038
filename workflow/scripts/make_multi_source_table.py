"""Snakemake script of rule make_multi_source_table."""

from tooltransfer import steps
from tooltransfer.runlog import run_step

s = snakemake  # noqa: F821
run_step(
    s.log[0],
    steps.make_multi_source_table,
    multi=list(s.input.multi),
    single=list(s.input.single),
    multi_source_csv=s.output.multi_source_csv,
    multi_source_md=s.output.multi_source_md,
    multi_source_tex=s.output.multi_source_tex,
    provenance=s.params.provenance,
    classifier=s.params.classifier,
)

"""Snakemake script of rule benchmark."""

from tooltransfer.smk import run_step
from tooltransfer.steps import bench

run_step(snakemake, bench.benchmark)  # noqa: F821

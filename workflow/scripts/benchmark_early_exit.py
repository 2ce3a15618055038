"""Snakemake script of rule benchmark_early_exit."""

from tooltransfer.smk import run_step
from tooltransfer.steps import bench

run_step(snakemake, bench.benchmark_early_exit)  # noqa: F821

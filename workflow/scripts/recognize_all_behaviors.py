"""Snakemake script of rule recognize_all_behaviors."""

from tooltransfer.smk import run_step
from tooltransfer.steps import recognition

run_step(snakemake, recognition.recognize_all_behaviors)  # noqa: F821

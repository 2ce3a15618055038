"""Snakemake script of rule recognize_context."""

from tooltransfer.smk import run_step
from tooltransfer.steps import recognition

run_step(snakemake, recognition.recognize_context)  # noqa: F821

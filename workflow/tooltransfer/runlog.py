"""Logging of workflow jobs to their Snakemake log file."""

from __future__ import annotations

import logging
import sys


def job_logger(log_path, name: str = "tooltransfer") -> logging.Logger:
    """A logger writing timestamped lines to ``log_path`` (and warnings to stderr)."""
    logger = logging.getLogger(name)
    logger.setLevel(logging.INFO)
    logger.handlers.clear()
    fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s", "%Y-%m-%d %H:%M:%S")
    handler = logging.FileHandler(log_path, mode="w")
    handler.setFormatter(fmt)
    logger.addHandler(handler)
    err = logging.StreamHandler(sys.stderr)
    err.setLevel(logging.WARNING)
    err.setFormatter(fmt)
    logger.addHandler(err)
    logger.propagate = False
    return logger


def run_step(log_path, step, *args, **kwargs):
    """Run ``step(*args, log=logger, **kwargs)``; a failure becomes one clear line on stderr.

    The traceback goes to the job's log file; Snakemake then reports the failed job.
    """
    log = job_logger(log_path)
    try:
        return step(*args, log=log, **kwargs)
    except Exception as err:  # noqa: BLE001 - every failure is reported the same way
        log.exception("failed")
        raise SystemExit(f"ERROR: {err}") from None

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
    err.addFilter(lambda record: not record.exc_info)  # tracebacks go to the log file only
    logger.addHandler(err)
    logger.propagate = False
    return logger


def run_step(log_path, step, *args, **kwargs):
    """Run ``step(*args, log=logger, **kwargs)``; a failure becomes one clear line on stderr.

    The job's log file gets that line and the traceback; stderr (what Snakemake shows) only
    ``ERROR: <message>``, one line naming the file and what is wrong. Snakemake then reports
    the failed job, removes its outputs and starts no further job.
    """
    log = job_logger(log_path)
    try:
        return step(*args, log=log, **kwargs)
    except Exception as err:  # noqa: BLE001 - every failure is reported the same way
        line = one_line(err)
        log.error(line, exc_info=True)  # the message, then the traceback, in the log file
        raise SystemExit(f"ERROR: {line}") from None


def one_line(err: BaseException) -> str:
    """An exception as one line: its message (lines joined), else its type's name."""
    text = " ".join(part.strip() for part in str(err).splitlines() if part.strip())
    return text or type(err).__name__

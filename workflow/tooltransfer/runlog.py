"""Logging of workflow jobs to their Snakemake log file."""

from __future__ import annotations

import logging
import os
import sys

from .errors import one_line


def job_logger(log_path, name: str = "tooltransfer") -> logging.Logger:
    """A logger writing timestamped lines to ``log_path`` (and warnings to stderr).

    The file is emptied, then appended to: a job of a killed run that still writes to the
    same log adds its lines at the end instead of writing over this job's.
    """
    logger = logging.getLogger(name)
    logger.setLevel(logging.INFO)
    logger.handlers.clear()
    fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s", "%Y-%m-%d %H:%M:%S")
    open(log_path, "w").close()
    handler = logging.FileHandler(log_path, mode="a")
    handler.setFormatter(fmt)
    logger.addHandler(handler)
    err = logging.StreamHandler(sys.stderr)
    err.setLevel(logging.WARNING)
    err.setFormatter(fmt)
    err.addFilter(lambda record: not record.exc_info)  # tracebacks go to the log file only
    logger.addHandler(err)
    logger.propagate = False
    return logger


def run_logged(log_path, step, *args, **kwargs):
    """Run ``step(*args, log=logger, **kwargs)``; a failure becomes one clear line on stderr.

    Scripts call their step through :func:`tooltransfer.smk.run_step`, which calls this.

    The job's log file gets that line and the traceback; stderr (what Snakemake shows) only
    ``ERROR: <message>``, one line naming the file and what is wrong. Snakemake then reports
    the failed job, removes its outputs and starts no further job.

    In a Snakemake script job (a ``snakemake`` object in ``__main__``) the process ends right
    after that line (``os._exit(1)``, logs and streams flushed) instead of unwinding the
    interpreter: tearing down torch, numba and pandas takes about a second, and Snakemake,
    which learns of the failure only when the process ends, would start the next ready job
    in that second. Elsewhere ``SystemExit`` is raised.
    """
    log = job_logger(log_path)
    try:
        return step(*args, log=log, **kwargs)
    except Exception as err:  # noqa: BLE001 - every failure is reported the same way
        line = one_line(err)
        log.error(line, exc_info=True)  # the message, then the traceback, in the log file
        if getattr(sys.modules.get("__main__"), "snakemake", None) is not None:
            _exit_now(f"ERROR: {line}")
        raise SystemExit(f"ERROR: {line}") from None


def _exit_now(line: str) -> None:
    """Print ``line`` to stderr and end the process with status 1 at once."""
    logging.shutdown()
    sys.stdout.flush()
    print(line, file=sys.stderr, flush=True)
    os._exit(1)

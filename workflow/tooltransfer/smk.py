"""The one way a workflow script calls its step: ``run_step(snakemake, <module>.<step>)``
(a function of :mod:`tooltransfer.steps`, in the module of the rule's file).

A step is a function of keyword-only arguments named after its rule's ``input``, ``output``,
``params`` and ``wildcards`` names (plus ``threads`` where it takes it, and ``log``, the job's
logger). Swapping two files of a rule cannot go unnoticed: a name the step does not know, or
one it lacks, is a ``TypeError`` naming it.

Decisions:
- Every file of ``input``/``output`` must be named: an unnamed file would have no
  keyword, so it is refused with one line naming the rule.
- A named entry that is a list (``name=[...]`` or an input function) arrives as a list of
  strings, a single file as a string; params arrive as Snakemake resolved them.
- ``threads`` is passed only to steps that take it (most steps run single-threaded); so are
  the :data:`LOGGING_RESOURCES` (``log_every``: how often TL training logs its losses).
"""

from __future__ import annotations

import inspect

from . import arithmetic, runlog

SECTIONS = ("input", "output", "params", "wildcards")
#: settings that change only what a job logs, handed to the job as resources (which, unlike
#: params, are no rerun trigger): changing them reruns nothing
LOGGING_RESOURCES = ("log_every",)


def _entries(section, what: str, rule: str) -> dict:
    """The named entries of one Snakemake section (files as strings); refuses unnamed files."""
    named = dict(section.items())
    if what == "params":
        return named
    covered = sum(len(v) if isinstance(v, list) else 1 for v in named.values())
    if what != "wildcards" and covered < len(section):
        raise ValueError(f"rule {rule}: {len(section) - covered} unnamed {what} entries; name every {what} file")
    return {k: [str(x) for x in v] if isinstance(v, list) else str(v) for k, v in named.items()}


def step_kwargs(smk, step) -> dict:
    """The keyword arguments of ``step`` for the Snakemake job ``smk`` (all but ``log``)."""
    rule = getattr(smk, "rule", "?")
    kwargs: dict = {}
    for what in SECTIONS:
        for name, value in _entries(getattr(smk, what), what, rule).items():
            if name in kwargs:
                raise ValueError(f"rule {rule}: {what} name {name!r} is also the name of another entry")
            kwargs[name] = value
    taken = inspect.signature(step).parameters
    if "threads" in taken:
        kwargs["threads"] = smk.threads
    for name in LOGGING_RESOURCES:
        if name in taken and name in dict(smk.resources.items()):
            kwargs[name] = getattr(smk.resources, name)
    return kwargs


def run_step(smk, step):
    """Run ``step`` with the job's names as keywords, logging to the job's log file.

    A failure becomes one line on stderr (see :func:`tooltransfer.runlog.run_logged`).
    """
    if len(smk.log) != 1:
        raise SystemExit(f"ERROR: rule {getattr(smk, 'rule', '?')}: one log file expected, got {len(smk.log)}")
    try:
        arithmetic.check_job()
        kwargs = step_kwargs(smk, step)
    except (ValueError, RuntimeError) as err:
        raise SystemExit(f"ERROR: {err}") from None
    return runlog.run_logged(smk.log[0], step, **kwargs)

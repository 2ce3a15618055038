"""The workflow's code as its results record it: one content digest of what computes them.

The digest covers the Snakefile and everything under ``workflow/`` (rules, scripts, schemas,
the package), by content: docs and configs are left out (the config is recorded on its own).
Every result file records the digest of the code that made it (``code``), and the archive
refuses results whose code is not the code it packs (:func:`check_code`).
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

#: the environment variable that names the workflow's base directory to its jobs (the Snakefile sets it)
BASEDIR_VARIABLE = "TOOLTRANSFER_WORKFLOW"
#: the base directory of the package's own checkout (used where the variable is not set)
BASEDIR = Path(__file__).resolve().parents[2]
#: what the digest covers, under the base directory
CODE_PATHS = ("Snakefile", "workflow")
_SKIP_PARTS = ("__pycache__", ".snakemake")
_SKIP_SUFFIXES = (".pyc", ".egg-info")


def code_files(basedir=BASEDIR) -> list[str]:
    """The files the digest covers, relative to ``basedir``, sorted."""
    base = Path(basedir)
    out = []
    for name in CODE_PATHS:
        p = base / name
        files = [p] if p.is_file() else sorted(f for f in p.rglob("*") if f.is_file()) if p.is_dir() else []
        for f in files:
            rel = f.relative_to(base)
            if not any(part in _SKIP_PARTS or part.endswith(_SKIP_SUFFIXES) for part in rel.parts):
                out.append(rel.as_posix())
    return sorted(out)


def code_digest(basedir=BASEDIR) -> str:
    """Hex sha256 over the covered files' relative paths and contents."""
    h = hashlib.sha256()
    for rel in code_files(basedir):
        h.update(rel.encode() + b"\0" + hashlib.sha256((Path(basedir) / rel).read_bytes()).digest())
    return h.hexdigest()


@functools.cache
def recorded() -> dict:
    """The ``code`` entry of a file a job writes: the digest of the workflow that runs it."""
    return {"sha256": code_digest(os.environ.get(BASEDIR_VARIABLE) or BASEDIR)}


def check_code(entries, current: str) -> None:
    """Refuse, in one line, a result whose ``code`` entry is not the ``current`` digest.

    ``entries``: ``(path, code entry)`` of every result file to be archived.
    """
    for path, entry in entries:
        found = digests_in(entry)
        if not found:
            raise ValueError(f"{path}: records no code digest (made by an older workflow): rerun it to archive it")
        other = sorted(found - {current})
        if other:
            raise ValueError(
                f"{path}: made by other code (sha256 {other[0][:12]}…) than the workflow's now "
                f"({current[:12]}…), which the archive would pack: rerun the results with this code "
                f"(snakemake --cores 2 --forceall) or archive from the code that made them"
            )


def digests_in(entry) -> set[str]:
    """The code digests a file's ``code`` entry names (one, or one per job that made it)."""
    if isinstance(entry, dict) and "sha256" in entry:
        return {str(entry["sha256"])}
    if isinstance(entry, dict):
        return set().union(*(digests_in(v) for v in entry.values())) if entry else set()
    return set()


#: the result files whose code the planning note checks (globs under the working directory)
RESULT_GLOBS = ("results/transfer/*/*.json", "results/recognition/*/*.json")


def code_note(workdir=".", basedir=None, globs=RESULT_GLOBS, sample: int = 5) -> str | None:
    """A planning note where results were made by other code than the workflow's now, else None.

    Cheap where nothing changed: only result files older than the newest code file are
    candidates (``stat`` only), and of those the ``sample`` oldest are read.
    """
    import json

    base = Path(basedir or os.environ.get(BASEDIR_VARIABLE) or BASEDIR)
    newest = max((os.stat(base / f).st_mtime for f in code_files(base)), default=0.0)
    older = sorted((p.stat().st_mtime, p) for g in globs for p in Path(workdir).glob(g) if p.stat().st_mtime < newest)
    if not older:
        return None
    current = code_digest(base)
    other = []
    for _, path in older[:sample]:
        try:
            entry = json.loads(path.read_text(encoding="utf-8")).get("code")
        except (OSError, ValueError, AttributeError):
            continue
        if digests_in(entry) != {current}:
            other.append(path)
    if not other:
        return None
    return (
        f"note: {len(older)} result files are older than the workflow's code, and {len(other)} of the "
        f"{min(sample, len(older))} oldest (e.g. {other[0]}) were made by other code: a change of code "
        "reruns nothing by itself; rerun what the change affects (snakemake --forcerun RULE ...) or "
        "everything (--forceall); `snakemake archive` refuses results of other code"
    )

"""Write-then-rename, so that no reader ever sees a half-written output.

The rename is fenced (:func:`tooltransfer.io.locks.fenced`): a job of a Snakemake run that a
later run has superseded cannot put its output over the later run's.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import tempfile
from pathlib import Path

from .locks import fenced


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _temporary_re(path: Path, suffix: str) -> re.Pattern:
    """Names :func:`atomic_path` gives the temporaries of ``path`` (mkstemp: 8 random chars)."""
    return re.compile(rf"^\.{re.escape(path.name)}\.[a-z0-9_]{{8}}{re.escape(suffix)}$")


def remove_stale_temporaries(path, suffix: str | None = None) -> list[Path]:
    """Remove temporaries of ``path`` left by a writer that was killed (SIGKILL runs no cleanup).

    Safe in a workflow: no two jobs write the same output at the same time.
    """
    path = Path(path)
    pattern = _temporary_re(path, path.suffix if suffix is None else suffix)
    removed = []
    try:
        entries = list(os.scandir(path.parent))
    except FileNotFoundError:
        return removed
    for e in entries:
        if pattern.match(e.name) and e.is_file(follow_symlinks=False):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(e.path)
                removed.append(Path(e.path))
    return removed


class WriteError(OSError):
    """Writing an output failed (a full disk, a quota, a size limit); the message names it."""

    def __str__(self) -> str:
        return str(self.strerror)


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    On any exception the temporary file is removed and ``path`` is left untouched; a full disk
    (or quota, size limit, read-only or I/O error) becomes :class:`WriteError` naming ``path``.
    The temporaries of an earlier writer of ``path`` that was killed are removed first.
    ``suffix`` defaults to that of ``path`` (some writers, e.g. numpy, add one otherwise).
    """
    path = Path(path)
    suffix = path.suffix if suffix is None else suffix
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path, suffix)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual permissions
    try:
        yield Path(tmp)
        replace(tmp, path)
    except WriteError:
        _discard(tmp)
        raise
    except OSError as err:
        _discard(tmp)
        if err.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS):
            raise WriteError(err.errno, f"{path}: cannot write ({err.strerror or err})") from None
        raise
    except BaseException:
        _discard(tmp)
        raise


def _discard(tmp) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)


def replace(src, dst) -> None:
    """``os.replace(src, dst)``, refused for a job of a superseded run (see the module doc)."""
    with fenced(dst):
        os.replace(src, dst)


def write_text(path, text: str) -> None:
    """Atomically write ``text`` to ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)

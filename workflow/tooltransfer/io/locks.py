"""Resume after a killed run without ``--unlock``: stale Snakemake locks are recognised and removed.

Snakemake locks a working directory by writing ``.snakemake/locks/<n>.{input,output}.lock`` and
removes them when it exits, but a run killed with SIGKILL (or by the OOM killer, a lost node,
a closed terminal without ``nohup``) cannot, and every later run stops with "Directory cannot
be locked" until the user runs ``snakemake --unlock``.

The Snakefile calls :func:`claim` while it is parsed, in the Snakemake process that then takes
the lock. :func:`claim` leaves an owner file ``.snakemake/locks/tooltransfer-owner.<host>.<pid>``
naming that process. When lock files are present, they are stale if every owner file names a
process on this host that no longer runs (pid and start time checked, so a reused pid does not
count): then they are removed and the run goes on. Locks held by a live process, by a process
on another host (shared file system), or without any owner file (a Snakemake run not started
by this workflow's Snakefile) are left alone, and Snakemake refuses to run as usual.

Snakemake removes the whole ``locks`` folder, owner files included, when it exits normally.
"""

from __future__ import annotations

import os
import socket
import sys
from pathlib import Path

LOCK_DIR = Path(".snakemake", "locks")
OWNER_PREFIX = "tooltransfer-owner."


def _start_time(pid: int) -> str | None:
    """Start time of process ``pid`` (clock ticks since boot, Linux), None if unknown or gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def _alive(pid: int, start: str) -> bool:
    if Path("/proc").is_dir() and Path("/proc/self/stat").exists():
        now = _start_time(pid)
        return now is not None and (start in ("", "?") or now == start)
    try:  # no /proc: signal 0 only tells whether the pid exists
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _owners(lock_dir: Path) -> list[tuple[Path, str, int, str]]:
    """(file, host, pid, start time) of each owner file."""
    out = []
    for f in sorted(lock_dir.glob(f"{OWNER_PREFIX}*")):
        try:
            host, pid, start = f.read_text().split()[:3]
            out.append((f, host, int(pid), start))
        except (OSError, ValueError):
            out.append((f, "?", -1, "?"))  # unreadable: treated as foreign, never as stale
    return out


def _lock_files(lock_dir: Path) -> list[Path]:
    return sorted(p for p in lock_dir.glob("*.lock") if p.is_file())


def stale_locks(workdir=".") -> list[Path]:
    """The lock files of ``workdir`` if they are stale (see the module doc), else ``[]``."""
    lock_dir = Path(workdir, LOCK_DIR)
    locks = _lock_files(lock_dir)
    if not locks:
        return []
    owners = _owners(lock_dir)
    host = socket.gethostname()
    if not owners or any(h != host or pid < 0 or _alive(pid, start) for _, h, pid, start in owners):
        return []
    return locks


def claim(workdir=".", pid: int | None = None, say=None) -> list[Path]:
    """Remove stale locks of ``workdir``, then record this process as a would-be lock owner.

    Returns the lock files removed. Writes nothing when live locks are present (this run will
    be refused by Snakemake, correctly). ``say`` gets a one-line notice when locks are removed
    (default: stderr).
    """
    lock_dir = Path(workdir, LOCK_DIR)
    pid = os.getpid() if pid is None else pid
    removed = stale_locks(workdir)
    if removed:
        dead = sorted({o[2] for o in _owners(lock_dir)})
        for f in removed:
            f.unlink(missing_ok=True)
        (say or _stderr)(
            f"tooltransfer: removed the stale lock of a killed Snakemake run (pid {', '.join(map(str, dead))}) "
            f"in {Path(workdir).resolve()}; resuming"
        )
    if _lock_files(lock_dir):
        return removed  # held by a live run: Snakemake will refuse this one
    host = socket.gethostname()
    for f, h, opid, start in _owners(lock_dir):  # owner files of runs that are gone
        if h == host and opid >= 0 and opid != pid and not _alive(opid, start):
            f.unlink(missing_ok=True)
    lock_dir.mkdir(parents=True, exist_ok=True)
    owner = lock_dir / f"{OWNER_PREFIX}{host}.{pid}"
    owner.write_text(f"{host} {pid} {_start_time(pid) or '?'}\n")
    return removed


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr)

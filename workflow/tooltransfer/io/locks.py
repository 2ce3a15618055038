"""Resume after a killed run without ``--unlock``, and never let a job of a dead run replace a later run's output.

Snakemake locks a working directory by writing ``.snakemake/locks/<n>.{input,output}.lock`` and
removes them when it exits, but a run killed with SIGKILL (or by the OOM killer, a lost node,
a closed terminal without ``nohup``) cannot, and every later run stops with "Directory cannot
be locked" until the user runs ``snakemake --unlock``.

The Snakefile calls :func:`claim` while it is parsed, in the Snakemake process that then takes
the lock. :func:`claim` leaves an owner file ``.snakemake/locks/tooltransfer-owner.<host>.<pid>``
naming that process. When lock files are present, they are stale if every owner file names a
process on this host that no longer runs (pid and start time checked, so a reused pid does not
count) and no job of that run runs either: then they are removed and the run goes on. Locks
held by a live process, by a process on another host (shared file system), or without any owner
file (a Snakemake run not started by this workflow's Snakefile) are left alone, and Snakemake
refuses to run as usual. So are the locks of a dead run whose jobs still run (Snakemake killed
alone, its jobs reparented): :func:`claim` says so in one line naming those processes.

Fencing. When a run starts executing (the Snakefile's ``onstart``), :func:`begin_run` writes
its token (host, pid, start time) to ``.snakemake/tooltransfer-run`` and puts the token and
that file's path in the environment that its jobs inherit; the jobs of a run are found by that
variable. Every output is renamed into place by :func:`tooltransfer.io.atomic.replace`, inside
:func:`fenced`: a job whose token is no longer the file's (a later run has started) is refused,
and leaves the later run's output alone. Both sides hold a ``flock`` on the token file, so no
rename of a superseded job can slip in after a later run has taken over.

Snakemake removes the whole ``locks`` folder, owner files included, when it exits normally.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import socket
import sys
from pathlib import Path

LOCK_DIR = Path(".snakemake", "locks")
OWNER_PREFIX = "tooltransfer-owner."
#: the token of the run whose jobs may replace outputs (see the module doc)
RUN_FILE = Path(".snakemake", "tooltransfer-run")
#: environment of a run's jobs: its token, and the absolute path of the token file
RUN_ENV, RUN_FILE_ENV = "TOOLTRANSFER_RUN", "TOOLTRANSFER_RUN_FILE"


class SupersededRunError(RuntimeError):
    """A job of a run that a later run has superseded tried to replace an output."""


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


def run_token(pid: int | None = None) -> str:
    """``host:pid:start time`` of a process (default: this one): a run's name in its jobs' environment."""
    pid = os.getpid() if pid is None else pid
    return f"{socket.gethostname()}:{pid}:{_start_time(pid) or '?'}"


def _token_pid(token: str) -> str:
    parts = token.split(":")
    return f"pid {parts[1]}" if len(parts) == 3 else repr(token)


def run_processes(token: str) -> list[tuple[int, str]]:
    """(pid, command line) of the live processes of this host whose environment names run ``token``.

    These are the jobs the run started (and what they started). Empty without ``/proc``.
    """
    needle = f"{RUN_ENV}={token}".encode()
    found = []
    try:
        entries = [d for d in Path("/proc").iterdir() if d.name.isdigit()]
    except OSError:
        return found
    for d in entries:
        try:
            if needle not in (d / "environ").read_bytes().split(b"\0"):
                continue
            if (d / "stat").read_text().rsplit(")", 1)[1].split()[0] == "Z":
                continue
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
        except (OSError, IndexError):
            continue  # gone meanwhile, or another user's
        found.append((int(d.name), cmd))
    return sorted(found)


def _dead_owners(lock_dir: Path):
    """The owner files if every one names a dead process of this host, else None."""
    owners = _owners(lock_dir)
    host = socket.gethostname()
    if not owners or any(h != host or pid < 0 or _alive(pid, start) for _, h, pid, start in owners):
        return None
    return owners


def _jobs_of(owners) -> list[tuple[int, str]]:
    return sorted({p for _, h, pid, start in owners for p in run_processes(f"{h}:{pid}:{start}")})


def stale_locks(workdir=".") -> list[Path]:
    """The lock files of ``workdir`` if they are stale (see the module doc), else ``[]``."""
    lock_dir = Path(workdir, LOCK_DIR)
    locks = _lock_files(lock_dir)
    owners = _dead_owners(lock_dir) if locks else None
    if owners is None or _jobs_of(owners):
        return []
    return locks


def _describe_jobs(jobs, most: int = 4) -> str:
    def short(cmd: str) -> str:
        return cmd if len(cmd) <= 100 else cmd[:97] + "..."

    shown = ", ".join(f"pid {pid} {short(cmd)}" for pid, cmd in jobs[:most])
    return shown + (f" and {len(jobs) - most} more" if len(jobs) > most else "")


def claim(workdir=".", pid: int | None = None, say=None) -> list[Path]:
    """Remove stale locks of ``workdir``, then record this process as a would-be lock owner.

    Returns the lock files removed. Writes nothing when live locks are present (this run will
    be refused by Snakemake, correctly), nor when the dead owner's jobs still run (then ``say``
    gets one line naming them). ``say`` gets a one-line notice when locks are removed
    (default: stderr).
    """
    say = say or _stderr
    lock_dir = Path(workdir, LOCK_DIR)
    pid = os.getpid() if pid is None else pid
    owners = _dead_owners(lock_dir) if _lock_files(lock_dir) else None
    removed = []
    if owners is not None:
        dead = ", ".join(str(o[2]) for o in owners)
        jobs = _jobs_of(owners)
        if jobs:
            say(
                f"tooltransfer: the lock of a killed Snakemake run (pid {dead}) in {Path(workdir).resolve()} is "
                f"kept: {len(jobs)} of its processes still run ({_describe_jobs(jobs)}); wait for them to end "
                f"or stop them (kill {' '.join(str(p) for p, _ in jobs)}), then run again"
            )
            return removed
        removed = _lock_files(lock_dir)
        for f in removed:
            f.unlink(missing_ok=True)
        say(
            f"tooltransfer: removed the stale lock of a killed Snakemake run (pid {dead}) "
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


def _flock(fh, how) -> None:
    with contextlib.suppress(OSError):  # a file system without locks: the token check alone
        fcntl.flock(fh.fileno(), how)


def _token_alive(token: str) -> bool:
    host, _, rest = token.partition(":")
    pid, _, start = rest.partition(":")
    return host == socket.gethostname() and pid.isdigit() and _alive(int(pid), start)


def begin_run(workdir=".") -> str | None:
    """Make this process the run whose jobs may replace outputs in ``workdir`` (Snakefile ``onstart``).

    Writes this process's :func:`run_token` to :data:`RUN_FILE` and sets :data:`RUN_ENV` and
    :data:`RUN_FILE_ENV` for the jobs it starts; from then on the jobs of any earlier run are
    refused by :func:`fenced`. Returns the token, or None (nothing changed) when the file names
    another run that is alive on this host (a ``--nolock`` run beside it: its jobs stay valid).
    """
    path = Path(workdir, RUN_FILE).resolve()
    token = run_token()
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as fh:
        _flock(fh, fcntl.LOCK_EX)
        fh.seek(0)
        current = fh.read().strip()
        if current and current != token and _token_alive(current):
            return None
        fh.seek(0)
        fh.truncate()
        fh.write(token + "\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.environ[RUN_ENV], os.environ[RUN_FILE_ENV] = token, str(path)
    return token


@contextlib.contextmanager
def fenced(target):
    """Hold the run token file while an output is put at ``target``; refuse a superseded job's.

    A no-op outside a run's jobs (no :data:`RUN_ENV`). Raises :class:`SupersededRunError`
    (one line naming ``target``) when the token file names another run, or is gone.
    """
    token, run_file = os.environ.get(RUN_ENV), os.environ.get(RUN_FILE_ENV)
    if not token or not run_file:
        yield
        return
    try:
        fh = open(run_file)  # noqa: SIM115 - closed below, after the check
    except FileNotFoundError:
        raise SupersededRunError(
            f"{target}: not replaced: {run_file} is gone, so this job of the Snakemake "
            f"run {_token_pid(token)} cannot tell whether a later run owns it"
        ) from None
    with fh:
        _flock(fh, fcntl.LOCK_SH)
        current = fh.read().strip()
        if current != token:
            raise SupersededRunError(
                f"{target}: not replaced: this job belongs to the Snakemake run {_token_pid(token)}, which has "
                f"been superseded by the run {_token_pid(current)} started since in this working directory"
            )
        yield


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr)

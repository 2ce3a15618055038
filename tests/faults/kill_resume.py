#!/usr/bin/env python3
"""Kill the tiny run with SIGKILL at random moments, resume it, and compare with a clean run.

    python tests/faults/kill_resume.py --times 10 --seed 0 --workdir /tmp/kill-resume

Under ``--workdir`` it makes ``reference/`` (one uninterrupted run, unless ``--reference`` names
a finished one) and ``killed/``: the same tiny run started, SIGKILLed as a whole process group
(Snakemake and every job it started) after a random delay, resumed with ``--rerun-incomplete``,
``--times`` times, then left to finish. It then checks that

* every resume started without ``--unlock`` and the final run finished (exit 0);
* a dry run of the killed workdir has nothing left to do;
* ``results/tables/*.csv`` and the per-projection ``results/transfer/**/*.json`` are
  byte-identical to the reference (other results files are compared and reported too);
* no temporary file of an interrupted write is left under ``results/``,

and prints a summary. Exit status 0 when every check passed. The code that runs is a snapshot
of the repository taken at the start (``--no-snapshot`` runs the repository itself), so edits
made while it runs cannot make the two runs differ.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
#: what a snapshot copies: everything the workflow reads from the repository
SNAPSHOT_ITEMS = ("Snakefile", "workflow", "config", "profiles", "envs")
#: results that must be byte-identical (globs under results/)
REQUIRED = ("tables/*.csv", "transfer/**/*.json")
#: temporary files of io.atomic (".<name>.<random><suffix>") and of a download (".<name>.part")
_TEMP_RE = re.compile(r"^\.(.+)\.([a-z0-9_]{8}|part)(\.[A-Za-z0-9]+)*$")


def snapshot(repo: Path, dest: Path) -> Path:
    """Copy what the workflow needs from ``repo`` to ``dest`` (caches left out)."""
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", ".snakemake")
    for item in SNAPSHOT_ITEMS:
        src = repo / item
        if src.is_dir():
            shutil.copytree(src, dest / item, ignore=ignore)
        elif src.exists():
            shutil.copy2(src, dest / item)
    return dest


def command(repo: Path, workdir: Path, *extra: str) -> list[str]:
    """The tiny run of ``repo`` in ``workdir``."""
    return [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(repo / "Snakefile"),
        "--directory",
        str(workdir),
        "--configfile",
        str(repo / "config" / "config.yaml"),
        str(repo / "config" / "tiny.yaml"),
        "--cores",
        "2",
        *extra,
    ]


def environment(repo: Path) -> dict:
    """The environment of a run: the snapshot's package first on the path, no fixed hash seed."""
    env = dict(os.environ)
    env.pop("PYTHONHASHSEED", None)  # determinism must not depend on it
    env["PYTHONPATH"] = os.pathsep.join([str(repo / "workflow"), *filter(None, [env.get("PYTHONPATH")])])
    return env


def _log_name(logdir: Path, label: str) -> Path:
    logdir.mkdir(parents=True, exist_ok=True)
    return logdir / f"{label}.out"


def run(repo: Path, workdir: Path, *extra: str, logdir: Path, label: str, timeout: float = 3600) -> int:
    """Run the tiny run to its end; its output goes to ``logdir/label.out``. Returns the exit status."""
    workdir.mkdir(parents=True, exist_ok=True)
    with open(_log_name(logdir, label), "w") as out:
        return subprocess.run(
            command(repo, workdir, *extra), stdout=out, stderr=subprocess.STDOUT, env=environment(repo), timeout=timeout
        ).returncode


def _group_alive(pgid: int) -> list[int]:
    """PIDs still in process group ``pgid`` (Linux /proc)."""
    alive = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(int(d.name))
    return alive


def run_and_kill(repo: Path, workdir: Path, delay: float, *, logdir: Path, label: str) -> tuple[str, float, int]:
    """Start the run in its own process group; SIGKILL the whole group after ``delay`` s.

    Returns ``(outcome, elapsed, returncode)``: outcome ``"killed"``, or ``"finished"`` when the
    run ended by itself first.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    with open(_log_name(logdir, label), "w") as out:
        t0 = time.monotonic()
        proc = subprocess.Popen(
            command(repo, workdir, "--rerun-incomplete"),
            stdout=out,
            stderr=subprocess.STDOUT,
            env=environment(repo),
            start_new_session=True,
        )
        try:
            rc = proc.wait(timeout=delay)
            return "finished", time.monotonic() - t0, rc
        except subprocess.TimeoutExpired:
            pass
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        elapsed = time.monotonic() - t0
        for _ in range(100):  # the group's other members die asynchronously
            if not _group_alive(proc.pid):
                break
            time.sleep(0.05)
        left = _group_alive(proc.pid)
        if left:
            raise RuntimeError(f"processes {left} of the killed group {proc.pid} survived SIGKILL")
        return "killed", elapsed, -signal.SIGKILL


def interrupted_jobs(log: Path) -> list[str]:
    """Rules of the jobs a Snakemake output shows started but not finished (killed mid-job)."""
    running: dict[str, str] = {}
    rule = None
    for line in log.read_text(errors="replace").splitlines():
        m = re.match(r"^(?:local)?(?:rule|checkpoint) (\w+):$", line.strip())
        if m:
            rule = m.group(1)
            continue
        m = re.match(r"^jobid: (\d+)$", line.strip())
        if m and rule:
            running[m.group(1)] = rule
            rule = None
            continue
        m = re.match(r"^Finished jobid: (\d+)", line.strip())
        if m:
            running.pop(m.group(1), None)
    return sorted(running.values())


def _files(root: Path, patterns) -> dict[str, Path]:
    out = {}
    for pat in patterns:
        for p in sorted(root.glob(pat)):
            if p.is_file() and not p.name.startswith("."):
                out[str(p.relative_to(root))] = p
    return out


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def compare(reference: Path, other: Path) -> dict:
    """Byte comparison of two runs' results: required files and every other result file."""
    ref_res, oth_res = reference / "results", other / "results"
    report = {}
    for kind, patterns in (("required", REQUIRED), ("other", ("**/*",))):
        a, b = _files(ref_res, patterns), _files(oth_res, patterns)
        if kind == "other":
            req = set(_files(ref_res, REQUIRED)) | set(_files(oth_res, REQUIRED))
            a = {k: v for k, v in a.items() if k not in req}
            b = {k: v for k, v in b.items() if k not in req}
        report[kind] = {
            "compared": len(set(a) & set(b)),
            "missing": sorted(set(a) - set(b)),
            "extra": sorted(set(b) - set(a)),
            "different": sorted(k for k in set(a) & set(b) if _digest(a[k]) != _digest(b[k])),
        }
    return report


def leftover_temporaries(workdir: Path) -> list[str]:
    """Hidden temporary files of interrupted writes under ``results/`` and ``resources/``."""
    found = []
    for top in ("results", "resources"):
        for p in (workdir / top).rglob(".*"):
            if _TEMP_RE.match(p.name) or p.name.endswith(".partial"):
                found.append(str(p.relative_to(workdir)))
    return sorted(found)


def _nothing_to_do(repo: Path, workdir: Path, logdir: Path) -> bool:
    with open(_log_name(logdir, "dry-run"), "w") as out:
        res = subprocess.run(command(repo, workdir, "-n"), stdout=out, stderr=subprocess.STDOUT, env=environment(repo))
    text = _log_name(logdir, "dry-run").read_text()
    return res.returncode == 0 and "Nothing to be done" in text


def kill_resume(
    times: int,
    seed: int,
    workdir: Path,
    *,
    repo: Path = REPO,
    reference: Path | None = None,
    use_snapshot: bool = True,
    min_delay: float = 2.0,
    max_delay: float | None = None,
    say=print,
) -> dict:
    """The whole check; returns a summary dict (``ok`` True when every check passed)."""
    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    logdir = workdir / "logs"
    code = snapshot(repo, workdir / "repo") if use_snapshot else Path(repo)
    summary: dict = {"times": times, "seed": seed, "workdir": str(workdir), "code": str(code)}

    if reference is None:
        reference = workdir / "reference"
        if reference.exists():
            shutil.rmtree(reference)
        say(f"reference: uninterrupted tiny run in {reference}")
        t0 = time.monotonic()
        rc = run(code, reference, logdir=logdir, label="reference")
        summary["reference_s"] = round(time.monotonic() - t0, 1)
        if rc != 0:
            raise RuntimeError(f"the reference run failed (exit {rc}); see {logdir / 'reference.out'}")
        say(f"reference: finished in {summary['reference_s']} s")
    reference = Path(reference).resolve()
    ref_s = summary.get("reference_s") or 240.0
    if max_delay is None:
        # kills land all over the run: on average one every ~half a 1/times of it
        max_delay = max(min_delay + 2.0, ref_s / max(times, 1))

    killed = workdir / "killed"
    if killed.exists():
        shutil.rmtree(killed)
    rng = random.Random(seed)
    attempts, kills = [], 0
    t_start = time.monotonic()
    finished = False
    while kills < times:
        delay = rng.uniform(min_delay, max_delay)
        outcome, elapsed, rc = run_and_kill(code, killed, delay, logdir=logdir, label=f"attempt-{len(attempts)}")
        attempts.append(
            {
                "delay_s": round(delay, 2),
                "outcome": outcome,
                "rc": rc,
                "interrupted": interrupted_jobs(_log_name(logdir, f"attempt-{len(attempts)}"))
                if outcome == "killed"
                else [],
            }
        )
        refused = (
            "LockException" in _log_name(logdir, f"attempt-{len(attempts) - 1}").read_text()
            or "cannot be locked" in _log_name(logdir, f"attempt-{len(attempts) - 1}").read_text()
        )
        attempts[-1]["lock_refused"] = refused
        done = len(list((killed / "results" / "tables").glob("*.csv")))
        hit = attempts[-1]["interrupted"]
        say(
            f"attempt {len(attempts):2d}: {outcome} after {elapsed:5.1f} s"
            f"{' (refused: directory locked)' if refused else ''}"
            f"{'; jobs killed mid-run: ' + ', '.join(hit) if hit else ('; no job running' if outcome == 'killed' else '')}"
            f"; {done} table CSVs so far"
        )
        if refused:
            break
        if outcome == "finished":
            finished = rc == 0
            break
        kills += 1
    if not finished and not any(a["lock_refused"] for a in attempts):
        say("final: resuming to the end")
        rc = run(code, killed, "--rerun-incomplete", logdir=logdir, label="final")
        finished = rc == 0
        attempts.append(
            {
                "delay_s": None,
                "outcome": "finished" if rc == 0 else "failed",
                "rc": rc,
                "lock_refused": "cannot be locked" in _log_name(logdir, "final").read_text(),
            }
        )
    summary["kills"] = kills
    summary["resumes"] = len(attempts) - 1
    summary["attempts"] = attempts
    summary["killed_total_s"] = round(time.monotonic() - t_start, 1)
    summary["finished"] = finished
    summary["lock_refusals"] = sum(bool(a["lock_refused"]) for a in attempts)
    summary["jobs_killed_mid_run"] = sum(len(a.get("interrupted", [])) for a in attempts)
    summary["kills_mid_job"] = sum(bool(a.get("interrupted")) for a in attempts)
    summary["nothing_left_to_do"] = finished and _nothing_to_do(code, killed, logdir)
    summary["comparison"] = compare(reference, killed) if finished else None
    summary["leftover_temporaries"] = leftover_temporaries(killed)
    req = summary["comparison"]["required"] if finished else None
    summary["identical"] = bool(
        req and req["compared"] > 0 and not (req["missing"] or req["extra"] or req["different"])
    )
    summary["ok"] = bool(
        finished
        and summary["identical"]
        and summary["nothing_left_to_do"]
        and not summary["leftover_temporaries"]
        and summary["lock_refusals"] == 0
        and kills == times
    )
    return summary


def print_summary(s: dict, say=print) -> None:
    say("")
    say("kill-and-resume summary")
    say(f"  kills (SIGKILL to the whole process group): {s['kills']} of {s['times']} asked (seed {s['seed']})")
    say(f"  kills that hit running jobs: {s['kills_mid_job']} ({s['jobs_killed_mid_run']} jobs killed mid-run)")
    say(f"  resumes with --rerun-incomplete: {s['resumes']}; refused for a stale lock: {s['lock_refusals']}")
    say(f"  final run finished: {s['finished']}; nothing left to do afterwards: {s['nothing_left_to_do']}")
    if s.get("reference_s"):
        say(f"  time: reference {s['reference_s']} s, killed-and-resumed {s['killed_total_s']} s")
    c = s["comparison"]
    if c:
        r, o = c["required"], c["other"]
        say(
            f"  tables/*.csv + transfer/**/*.json: {r['compared']} compared, {len(r['different'])} different, "
            f"{len(r['missing'])} missing, {len(r['extra'])} extra -> "
            f"{'byte-identical' if s['identical'] else 'NOT identical'}"
        )
        for k in r["different"] + r["missing"] + r["extra"]:
            say(f"    {k}")
        say(
            f"  other results files: {o['compared']} compared, {len(o['different'])} different"
            + (f" ({', '.join(o['different'][:5])}{' …' if len(o['different']) > 5 else ''})" if o["different"] else "")
        )
    say(
        f"  temporaries of interrupted writes left: {len(s['leftover_temporaries'])}"
        + (f" ({', '.join(s['leftover_temporaries'][:5])})" if s["leftover_temporaries"] else "")
    )
    say(f"  RESULT: {'PASS' if s['ok'] else 'FAIL'}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--times", type=int, default=10, help="SIGKILLs before the run is let finish (default 10)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the kill delays (default 0)")
    ap.add_argument("--workdir", type=Path, required=True, help="scratch folder (reference/, killed/, logs/)")
    ap.add_argument("--reference", type=Path, help="a finished uninterrupted tiny run to compare with")
    ap.add_argument("--repo", type=Path, default=REPO, help="the workflow repository (default: this one)")
    ap.add_argument("--no-snapshot", action="store_true", help="run the repository itself, not a copy")
    ap.add_argument("--min-delay", type=float, default=2.0, help="shortest delay before a kill, s")
    ap.add_argument("--max-delay", type=float, help="longest delay before a kill, s (default: from the reference)")
    args = ap.parse_args(argv)
    s = kill_resume(
        args.times,
        args.seed,
        args.workdir,
        repo=args.repo,
        reference=args.reference,
        use_snapshot=not args.no_snapshot,
        min_delay=args.min_delay,
        max_delay=args.max_delay,
    )
    print_summary(s)
    return 0 if s["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())

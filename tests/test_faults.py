"""Faults and determinism: killed runs resume to the same bytes; two clean runs agree.

The slow tests share one uninterrupted tiny run (the reference), made from a snapshot of the
repository so that edits made meanwhile cannot make two runs differ. The full kill-and-resume
check (10 kills) is ``python tests/faults/kill_resume.py --times 10 --workdir DIR``.
"""

import contextlib
import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, run_process, snakemake_command

from tooltransfer.io import atomic, locks

_spec = importlib.util.spec_from_file_location("kill_resume", ROOT / "tests" / "faults" / "kill_resume.py")
kill_resume = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(kill_resume)


# ---------------------------------------------------------------- stale locks (fast)
def _lock(workdir, owner_pid=None, host=None, start=None):
    d = workdir / locks.LOCK_DIR
    d.mkdir(parents=True, exist_ok=True)
    (d / "0.input.lock").write_text("a\n")
    (d / "0.output.lock").write_text("b\n")
    if owner_pid is not None:
        host = host or socket.gethostname()
        start = start or locks._start_time(owner_pid) or "?"
        (d / f"{locks.OWNER_PREFIX}{host}.{owner_pid}").write_text(f"{host} {owner_pid} {start}\n")
    return d


def _dead_pid():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_lock_of_a_killed_run_is_removed(tmp_path):
    d = _lock(tmp_path, owner_pid=_dead_pid())
    said = []
    removed = locks.claim(tmp_path, say=said.append)
    assert sorted(p.name for p in removed) == ["0.input.lock", "0.output.lock"]
    assert not list(d.glob("*.lock"))
    assert len(said) == 1 and "removed the stale lock of a killed Snakemake run" in said[0]
    assert [p.name for p in d.iterdir()] == [f"{locks.OWNER_PREFIX}{socket.gethostname()}.{os.getpid()}"]


def test_lock_of_a_live_run_is_kept(tmp_path):
    with subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"]) as live:
        try:
            d = _lock(tmp_path, owner_pid=live.pid)
            assert locks.claim(tmp_path, say=print) == []
            assert len(list(d.glob("*.lock"))) == 2
            assert not (d / f"{locks.OWNER_PREFIX}{socket.gethostname()}.{os.getpid()}").exists()
        finally:
            live.kill()


@pytest.mark.parametrize("case", ["no owner file", "other host"])
def test_locks_that_cannot_be_judged_are_kept(tmp_path, case):
    if case == "no owner file":  # e.g. a Snakemake run of another Snakefile
        d = _lock(tmp_path)
    else:  # a shared file system: that host's processes cannot be seen from here
        d = _lock(tmp_path, owner_pid=_dead_pid(), host="some-other-node")
    assert locks.claim(tmp_path, say=print) == []
    assert len(list(d.glob("*.lock"))) == 2


def test_a_reused_pid_does_not_keep_a_stale_lock(tmp_path):
    _lock(tmp_path, owner_pid=os.getpid(), start="1")  # this pid, but another start time
    assert len(locks.stale_locks(tmp_path)) == 2


def _process_of_run(token):
    """A live process whose environment names run ``token``, as a job of that run's would."""
    env = dict(os.environ, **{locks.RUN_ENV: token})
    return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"], env=env)


def test_lock_of_a_killed_run_is_kept_while_its_jobs_run(tmp_path):
    dead = _dead_pid()
    d = _lock(tmp_path, owner_pid=dead)
    job = _process_of_run(f"{socket.gethostname()}:{dead}:?")  # the owner file's start time is "?"
    try:
        said = []
        assert locks.claim(tmp_path, say=said.append) == [] and locks.stale_locks(tmp_path) == []
        assert len(list(d.glob("*.lock"))) == 2
        assert len(said) == 1 and "\n" not in said[0]
        assert said[0].startswith(
            f"tooltransfer: the lock of a killed Snakemake run (pid {dead}) in "
            f"{tmp_path.resolve()} is kept: 1 of its processes still run (pid {job.pid} "
        )
        assert said[0].endswith(f"wait for them to end or stop them (kill {job.pid}), then run again")
    finally:
        job.kill()
        job.wait()
    said = []
    assert len(locks.claim(tmp_path, say=said.append)) == 2  # the job is gone: now it is stale
    assert "removed the stale lock" in said[0]


def test_processes_of_a_run_are_found_by_their_environment():
    token = f"{socket.gethostname()}:1:test-{os.getpid()}"
    assert locks.run_processes(token) == []
    job = _process_of_run(token)
    try:
        ((pid, cmd),) = locks.run_processes(token)
        assert pid == job.pid and "time.sleep(60)" in cmd
        assert locks.run_processes(token + "0") == []  # another run's token does not match
    finally:
        job.kill()
        job.wait()


@pytest.fixture
def run_env():
    """No run token in this process's environment; whatever begin_run sets is removed afterwards."""
    keys = (locks.RUN_ENV, locks.RUN_FILE_ENV)
    saved = {k: os.environ.pop(k, None) for k in keys}
    yield
    for k, v in saved.items():
        os.environ.pop(k, None)
        if v is not None:
            os.environ[k] = v


def test_a_job_of_a_superseded_run_cannot_replace_a_later_runs_output(tmp_path, run_env):
    token = locks.begin_run(tmp_path)
    assert token == locks.run_token() and os.environ[locks.RUN_ENV] == token
    target = tmp_path / "results" / "projection.json"
    atomic.write_text(target, "old run\n")  # this run's own output: written
    later = f"{socket.gethostname()}:{_dead_pid()}:?"
    (tmp_path / locks.RUN_FILE).write_text(later + "\n")  # a later run took over (and ended)
    target.write_text("later run\n")
    with pytest.raises(locks.SupersededRunError) as err:
        atomic.write_text(target, "old run again\n")
    assert str(err.value) == (
        f"{target}: not replaced: this job belongs to the Snakemake run pid {os.getpid()}, "
        f"which has been superseded by the run pid {later.split(':')[1]} started since in "
        "this working directory"
    )
    assert target.read_text() == "later run\n"
    assert sorted(p.name for p in target.parent.iterdir()) == ["projection.json"]  # no temporary left
    (tmp_path / locks.RUN_FILE).unlink()  # the token file is gone: refused too
    with pytest.raises(locks.SupersededRunError, match="is gone, so this job"):
        atomic.write_text(target, "old run again\n")


def test_writes_outside_a_run_are_not_fenced(tmp_path, run_env):
    atomic.write_text(tmp_path / "x.txt", "plain\n")  # no run token in the environment
    assert (tmp_path / "x.txt").read_text() == "plain\n"


def test_a_new_run_supersedes_a_dead_one_but_not_a_live_one(tmp_path, run_env):
    run_file = tmp_path / locks.RUN_FILE
    run_file.parent.mkdir(parents=True)
    run_file.write_text(f"{socket.gethostname()}:{_dead_pid()}:?\n")
    assert locks.begin_run(tmp_path) == locks.run_token()  # the dead run is superseded
    assert run_file.read_text() == locks.run_token() + "\n"
    code = "from tooltransfer.io.locks import begin_run; print(begin_run())"
    other = run_process([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    assert other.stdout.strip() == "None"  # this (live) process's run keeps the token
    assert run_file.read_text() == locks.run_token() + "\n"


def test_atomic_write_removes_temporaries_of_a_killed_writer(tmp_path):
    target = tmp_path / "table.csv"
    stale = tmp_path / ".table.csv.k1ll3d_x.csv"
    stale.write_text("half")
    other = tmp_path / ".other.csv.k1ll3d_x.csv"
    other.write_text("someone else's")
    atomic.write_text(target, "whole\n")
    assert target.read_text() == "whole\n" and not stale.exists() and other.exists()


# ---------------------------------------------------------------- the real workflow (slow)
@pytest.fixture(scope="module")
def code(tmp_path_factory):
    """A snapshot of the repository: every run of this module uses the same code."""
    return kill_resume.snapshot(ROOT, tmp_path_factory.mktemp("code") / "repo")


@pytest.fixture(scope="module")
def reference_run(code, tmp_path_factory):
    """One uninterrupted tiny run from scratch."""
    workdir = tmp_path_factory.mktemp("reference")
    t0 = time.monotonic()
    rc = kill_resume.run(code, workdir, logdir=workdir.parent / f"{workdir.name}-logs", label="reference")
    assert rc == 0, (workdir.parent / f"{workdir.name}-logs" / "reference.out").read_text()[-3000:]
    print(f"reference tiny run: {time.monotonic() - t0:.0f} s")
    return workdir


@pytest.mark.slow
def test_two_runs_from_scratch_give_byte_identical_tables(code, reference_run, tmp_path):
    """Same config, same machine, another working directory, no fixed PYTHONHASHSEED."""
    workdir = tmp_path / "again"
    assert kill_resume.run(code, workdir, logdir=tmp_path / "logs", label="again") == 0
    report = kill_resume.compare(reference_run, workdir)
    req = report["required"]
    assert len(list((workdir / "results" / "tables").glob("*.csv"))) == 7
    assert req["compared"] == 7 + 24, req  # 6 table CSVs and the transfer summary, 24 projection files
    assert not (req["different"] or req["missing"] or req["extra"]), req
    # every other result file too (features, recognition, figures, latents)
    assert not (report["other"]["different"] or report["other"]["missing"]), report["other"]


@pytest.mark.slow
def test_killed_three_times_and_resumed_gives_the_same_tables(code, reference_run, tmp_path):
    lines = []
    s = kill_resume.kill_resume(
        3, 1, tmp_path, repo=code, reference=reference_run, use_snapshot=False, max_delay=20.0, say=lines.append
    )
    kill_resume.print_summary(s, say=lines.append)
    print("\n".join(lines))
    assert s["kills"] == 3 and s["lock_refusals"] == 0 and s["finished"], lines
    assert s["nothing_left_to_do"], lines
    assert s["identical"], lines
    assert s["leftover_temporaries"] == [], lines
    assert s["ok"], lines


# A projection whose job is caught running: one tool, one projection, TL and the MLP only.
RACE_GRID = {
    "contexts": {"tools": ["metal-scissor"]},
    "tasks": ["cross_behavior"],
    "settings": ["aug"],
    "methods": ["tl"],
    "classifiers": ["mlp"],
}
RACE_TARGET = "results/transfer/aug/metal-scissor_2-stirring-slow__metal-scissor_3-stirring-fast.json"
# the alignment job the race stops (the expensive one, whose output the classification reads)
RACE_LATENT = "results/latent/aug/tl/metal-scissor_2-stirring-slow__metal-scissor_3-stirring-fast.npz"


def _race_snakemake(workdir, epochs, *args, background=False):
    """Snakemake with ``tl.epochs = epochs``: (exit status, output), or the process if in the background."""
    (workdir / f"epochs{epochs}.yaml").write_text(yaml.safe_dump({**RACE_GRID, "tl": {"epochs": epochs}}))
    cmd = [
        *snakemake_command(workdir, ROOT / "config" / "tiny.yaml", workdir / f"epochs{epochs}.yaml"),
        "--cores",
        "1",
        *args,
    ]
    if background:
        with open(workdir.parent / "background.out", "w") as out:
            return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    res = run_process(cmd, capture_output=True, text=True, check=False)
    return res.returncode, res.stdout + res.stderr


def _wait_for(predicate, timeout: float, what: str):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        found = predicate()
        if found:
            return found
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.mark.slow
def test_a_job_left_running_by_a_killed_snakemake_cannot_replace_a_later_result(tmp_path):
    """kill -9 of Snakemake alone: its projection job lives on, the lock is kept, and after
    ``--unlock`` and a run with another config the orphan's old-config result is refused."""
    work = tmp_path / "work"
    work.mkdir()
    first = _race_snakemake(work, 3, RACE_TARGET, background=True)
    token = locks.run_token(first.pid)
    try:
        jobs = _wait_for(
            lambda: (
                [p for p, cmd in locks.run_processes(token) if "align_projection" in cmd] and locks.run_processes(token)
            ),
            300,
            "the alignment job",
        )
        for pid, _ in jobs:  # hold the job (and its shell) still, so that the race is certain
            os.kill(pid, signal.SIGSTOP)
        os.kill(first.pid, signal.SIGKILL)  # Snakemake alone, not its process group
        first.wait()
        rc, out = _race_snakemake(work, 4)
        assert rc != 0
        kept = [ln for ln in out.splitlines() if ln.startswith("tooltransfer: the lock of a killed Snakemake run")]
        assert len(kept) == 1 and f"(pid {first.pid})" in kept[0], out[-3000:]
        assert all(f"pid {pid} " in kept[0] for pid, _ in jobs[:4]), kept[0]
        assert _race_snakemake(work, 4, "--unlock")[0] == 0  # the user forces it
        rc, out = _race_snakemake(work, 4, RACE_TARGET)
        assert rc == 0, out[-3000:]
        result, latent = (work / RACE_TARGET).read_bytes(), (work / RACE_LATENT).read_bytes()
        assert json.loads(result)["params"]["tl"]["epochs"] == 4
    finally:
        for pid, _ in locks.run_processes(token):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGCONT)
    _wait_for(lambda: not locks.run_processes(token), 300, "the orphaned job to end")
    # the old-config latents did not replace the new ones, nor did anything change the result
    assert (work / RACE_LATENT).read_bytes() == latent and (work / RACE_TARGET).read_bytes() == result
    # the orphaned alignment job refused to replace its file
    log = (work / "logs" / "align_projection" / "tl" / Path(RACE_LATENT).with_suffix(".log").name).read_text()
    assert (
        f"{RACE_LATENT}: not replaced: this job belongs to the Snakemake run pid {first.pid}, which has been "
        "superseded by the run pid " in log
    ), log[-2000:]
    assert not [p for p in (work / "results").rglob(".*")]  # its temporary was removed
    rc, out = _race_snakemake(work, 4, RACE_TARGET, "-n")
    assert rc == 0 and "Nothing to be done" in out, out[-2000:]


# ---------------------------------------------------------------- logs and progress (fast)
def test_every_rule_that_runs_code_logs_under_logs():
    import re

    files = [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]
    checked = 0
    for f in files:
        text = f.read_text()
        for m in re.finditer(
            r"^\s*(?:rule|checkpoint) (\w+):\n(.*?)(?=^\s*(?:rule|checkpoint) \w+:|\Z)", text, re.S | re.M
        ):
            name, body = m.groups()
            if not re.search(r"^\s+(script|shell|run|notebook|wrapper):", body, re.M):
                continue  # a target: no code runs
            log = re.search(r"^\s+log:\s*\n\s+(?:\w+=)?f?\"([^\"]+)\"", body, re.M)
            assert log, f"{f.name}: rule {name} has no log"
            assert log.group(1).startswith("logs/"), f"{f.name}: rule {name} logs to {log.group(1)}"
            checked += 1
    assert checked >= 15


def test_a_failing_step_shows_one_line_and_logs_the_traceback(tmp_path, capfd):
    from tooltransfer.runlog import run_logged

    def step(log):
        log.info("working")
        raise ValueError("data/x.csv: no valid row:\n  all 3 rows hold NaN")

    with pytest.raises(SystemExit) as err:
        run_logged(tmp_path / "job.log", step)
    assert str(err.value) == "ERROR: data/x.csv: no valid row: all 3 rows hold NaN"
    assert capfd.readouterr().err == ""  # the traceback is not shown, only the exit line
    text = (tmp_path / "job.log").read_text()
    assert "INFO working" in text and "ERROR data/x.csv: no valid row: all 3 rows hold NaN" in text
    assert "Traceback" in text and "ValueError" in text


def test_a_failing_script_job_exits_at_once_after_its_line(tmp_path):
    """In a Snakemake script job the process ends right after the ERROR line (no slow teardown)."""
    marker = tmp_path / "atexit-ran"
    code = f"""
import atexit, __main__
from tooltransfer.runlog import run_logged
__main__.snakemake = object()  # what Snakemake's script preamble defines
atexit.register(lambda: open({str(marker)!r}, "w").close())

def step(log):
    log.info("working")
    raise ValueError("data/x.csv: no valid row")

run_logged({str(tmp_path / "job.log")!r}, step)
"""
    res = run_process([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert res.returncode == 1 and res.stderr == "ERROR: data/x.csv: no valid row\n"
    assert not marker.exists()  # the interpreter was not unwound
    text = (tmp_path / "job.log").read_text()
    assert "INFO working" in text and "Traceback" in text  # the log was flushed


def test_tl_progress_names_projection_epoch_loss_and_repeat():
    from tooltransfer.methods.tl import _progress as _tl_progress

    entries = [(r, m) for r in range(2) for m in ("audio", "effort")]
    line = _tl_progress("a_2-stirring-slow -> b_3-stirring-fast [aug]", 25, 500, [0.5, 0.3, 0.2, 0.2], entries)
    assert line == (
        "a_2-stirring-slow -> b_3-stirring-fast [aug] TL epoch 25/500: mean loss 0.3000 "
        "(min 0.2000, max 0.5000); by repeat 1:0.4000 2:0.2000"
    )

"""Shared test helpers: Snakemake commands, configs, the one workflow run of the fast tests.

``python -m pytest`` runs the fast tests (``-m "not slow"`` is in pyproject's addopts): unit
tests plus one small workflow run (:func:`shared_run`, made once per session). ``python -m
pytest -m slow`` runs the rest (faults, the report in Chromium, SLURM, the benchmark, other
workflow runs); ``.ci/run`` runs both and installs their system packages first.
"""

import contextlib
import copy
import os
import pickle
import signal
import subprocess
import sys
import threading
import types
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
#: seconds any process a test starts may run, the shared run included; past it the process
#: (and its process group) is killed and the test fails with the tail of its output
DEADLINE = float(os.environ.get("TOOLTRANSFER_TEST_DEADLINE", "1800"))
#: the configs of the shared run: the tiny grid, one setting, one repeat
SHARED_RUN_CONFIGS = (ROOT / "config" / "tiny.yaml", ROOT / "tests" / "small_run.yaml")


def snakemake_command(workdir, *configfiles, root=ROOT) -> list[str]:
    """Snakemake on this workflow in ``workdir``: config/config.yaml with ``configfiles`` layered on."""
    return [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(Path(root) / "Snakefile"),
        "--directory",
        str(workdir),
        "--configfile",
        str(Path(root) / "config" / "config.yaml"),
        *map(str, configfiles),
    ]


def _tail(text, n=4000) -> str:
    if text is None:
        return ""
    if isinstance(text, bytes):
        text = text.decode(errors="replace")
    return text[-n:]


def run_process(cmd, *, timeout=None, check=False, input=None, capture_output=False, **kwargs):
    """:func:`subprocess.run` with a deadline (:data:`DEADLINE` unless ``timeout``): a process
    still running at it is killed with its process group and the test fails with its output."""
    timeout = DEADLINE if timeout is None else timeout
    if capture_output:
        kwargs["stdout"] = kwargs["stderr"] = subprocess.PIPE
    if input is not None:
        kwargs["stdin"] = subprocess.PIPE
    kwargs.setdefault("start_new_session", True)
    with subprocess.Popen(cmd, **kwargs) as proc:
        try:
            out, err = proc.communicate(input, timeout=timeout)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
            pytest.fail(
                f"{' '.join(map(str, cmd))[:300]}: still running after {timeout:.0f} s "
                f"(TOOLTRANSFER_TEST_DEADLINE), killed; its output ended:\n{_tail(out)}\n{_tail(err)}"
            )
    res = subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
    if check:
        res.check_returncode()
    return res


def load_config(*overlays):
    """The default config with overlay dicts merged in (as Snakemake merges --configfile)."""
    with open(ROOT / "config" / "config.yaml") as f:
        config = yaml.safe_load(f)
    for overlay in overlays:
        merge(config, copy.deepcopy(overlay))
    return config


def merge(base, overlay):
    for k, v in overlay.items():
        if isinstance(v, dict) and isinstance(base.get(k), dict):
            merge(base[k], v)
        else:
            base[k] = v
    return base


@pytest.fixture
def config():
    return load_config()


def run_snakemake(workdir, *args, configfiles=SHARED_RUN_CONFIGS, check=True):
    """Snakemake in ``workdir`` (PYTHONHASHSEED fixed); fails the test with its output if ``check``."""
    env = dict(os.environ, PYTHONHASHSEED="0")
    res = run_process([*snakemake_command(workdir, *configfiles), *args], capture_output=True, text=True, env=env)
    if check and res.returncode != 0:
        pytest.fail(f"snakemake {' '.join(args)} failed:\n{res.stdout[-3000:]}\n{res.stderr[-6000:]}")
    return res


def planned_jobs(res) -> dict[str, int]:
    """Job counts per rule from a dry run's summary table."""
    counts, on = {}, False
    for line in res.stdout.splitlines():
        parts = line.split()
        if parts[:2] == ["job", "count"]:
            on = True
            continue
        if on and len(parts) == 2 and parts[1].isdigit():
            if parts[0] != "total":
                counts[parts[0]] = int(parts[1])
        elif on and parts and not set(parts[0]) <= {"-"}:
            on = False
    return counts


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist, every test of the shared run goes to one worker (``--dist loadgroup``),
    so that the tests which change it and put it back never overlap; they are marked
    ``shared_run`` (``-m "not shared_run"`` selects the unit tests alone)."""
    for item in items:
        if "shared_run" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("shared_run"))
            item.add_marker(pytest.mark.shared_run)


def _coordination_dir(tmp_path_factory) -> Path:
    """The folder all test processes of this session share: the session's base temporary
    folder, or under pytest-xdist the one above the workers' own."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _write_when_done(proc, path: Path) -> None:
    """Write the shared run's exit status to ``path`` (atomically) once it ends; past
    :data:`DEADLINE` kill it (and its jobs) and write the kill's status."""
    try:
        rc = proc.wait(timeout=DEADLINE)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        rc = proc.wait()
    tmp = path.with_suffix(".tmp")
    tmp.write_text(str(rc))
    tmp.replace(path)


@pytest.fixture(scope="session", autouse=True)
def _shared_run_started(request, tmp_path_factory):
    """Starts the shared run before the first test when any selected test needs it, so that
    it runs beside the unit tests; under pytest-xdist the first worker starts it and every
    worker finds it in the folder they share.

    The tests run on one torch/BLAS thread, as the workflow's jobs do: with two threads per
    process, thread pools spinning for a core that another process holds made the protocol
    tests several times slower.
    """
    from tooltransfer.threads import limited_threads

    with limited_threads(1):
        if not any("shared_run" in item.fixturenames for item in request.session.items):
            yield None
            return
        shared = _coordination_dir(tmp_path_factory)
        workdir, done = shared / "shared_run", shared / "shared_run.rc"
        try:
            workdir.mkdir()
        except FileExistsError:  # another worker started it
            yield workdir, done
            return
        log = workdir / "snakemake.log"
        env = dict(os.environ, PYTHONHASHSEED="0")
        with open(log, "w") as out:
            proc = subprocess.Popen(
                [*snakemake_command(workdir, *SHARED_RUN_CONFIGS), "--cores", "2"],
                stdout=out,
                stderr=subprocess.STDOUT,
                env=env,
                start_new_session=True,
            )
        waiter = threading.Thread(target=_write_when_done, args=(proc, done), daemon=True)
        waiter.start()
        try:
            yield workdir, done
        finally:
            if os.environ.get("PYTEST_XDIST_WORKER") and not request.session.shouldfail:
                waiter.join()  # another worker may still need it
            if proc.poll() is None:  # the session ended first (interrupted): stop the run and its jobs
                os.killpg(proc.pid, signal.SIGTERM)
                proc.wait()
            waiter.join()


@pytest.fixture(scope="session")
def shared_run(_shared_run_started):
    """The fast tests' one workflow run (:data:`SHARED_RUN_CONFIGS`), finished; its working directory.

    Tests may read it and dry-run it; a test that changes it puts it back as it was.
    """
    import time

    workdir, done = _shared_run_started
    log = workdir / "snakemake.log"
    start = time.monotonic()
    while not done.exists():
        if time.monotonic() - start > DEADLINE:
            pytest.fail(
                f"the shared run has not ended after {DEADLINE:.0f} s (TOOLTRANSFER_TEST_DEADLINE); "
                f"its log ends:\n{_tail(log.read_text(errors='replace'), 6000)}"
            )
        time.sleep(0.5)
    rc = int(done.read_text())
    if rc != 0:
        pytest.fail(f"the shared run failed (exit {rc}):\n{log.read_text()[-6000:]}")
    return workdir


def skip_or_fail(reason: str):
    """Skip with ``reason``, except in CI (``CI`` set), where a test that cannot run fails."""
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI must run every test: .ci/run installs what the slow tests need)")
    pytest.skip(reason)


class _Numpy1Pickler(pickle._Pickler):
    """Pickles numpy data as numpy 1.x wrote it: the globals named ``numpy.core.*``, not ``numpy._core.*``."""

    def save_global(self, obj, name=None):
        name = name or getattr(obj, "__qualname__", None) or obj.__name__
        module = pickle.whichmodule(obj, name)
        if not module.startswith("numpy._core"):
            return super().save_global(obj, name)
        module = "numpy.core" + module.removeprefix("numpy._core")
        if self.proto >= 4:
            self.save(module)
            self.save(name)
            self.write(pickle.STACK_GLOBAL)
        else:
            self.write(pickle.GLOBAL + f"{module}\n{name}\n".encode())
        self.memoize(obj)

    dispatch = {**pickle._Pickler.dispatch, types.FunctionType: save_global}


def write_numpy1_pickle(obj, path, protocol=4) -> Path:
    """Write ``obj`` to ``path`` as a numpy-1.x pickle (the released data files are such pickles)."""
    with open(path, "wb") as fh:
        _Numpy1Pickler(fh, protocol=protocol).dump(obj)
    return Path(path)


class _QuietHandler(SimpleHTTPRequestHandler):
    def __init__(self, *args, hits, **kwargs):
        self._hits = hits
        super().__init__(*args, **kwargs)

    def do_GET(self):
        self._hits.append(self.path)
        return super().do_GET()

    def log_message(self, *args):
        pass


@contextlib.contextmanager
def serve_folder(folder):
    """An HTTP server on localhost serving ``folder``: yields its base URL and the paths requested."""
    hits: list[str] = []
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), partial(_QuietHandler, hits=hits, directory=str(folder)))
    httpd.timeout = 5
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}", hits
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=5)

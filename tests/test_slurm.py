"""The SLURM profile: its job bundling (dry runs) and a real run on a single-node SLURM.

test_slurm_run_equals_local_run runs tests/slurm/run_slurm_check.sh: it starts munged,
slurmctld and slurmd on localhost, runs a small config through `--workflow-profile
profiles/slurm` and locally, and compares the tables. It needs root and SLURM installed
(`.ci/run` installs it: apt-get install slurmctld slurmd slurm-client munge); elsewhere it
is skipped with that reason (in CI it fails), and any other failure (a daemon that does not
start, a hung run) fails. All tests here are slow: the dry runs plan the paper config.
"""

import json
import os
import shutil
import signal
import subprocess
import sys

import pytest
from conftest import ROOT, run_process, skip_or_fail, snakemake_command

pytestmark = pytest.mark.slow

SCRIPT = ROOT / "tests" / "slurm" / "run_slurm_check.sh"
# The config the real run uses (layered on config/tiny.yaml): see tests/small_run.yaml.
CI_OVERLAY = ROOT / "tests" / "small_run.yaml"


def require_plugin():
    try:
        import snakemake_executor_plugin_slurm  # noqa: F401
    except ImportError:
        pytest.fail("snakemake-executor-plugin-slurm is missing: pip install -e '.[test]'")


def dry_run(tmp_path, *configs, extra=()):
    require_plugin()
    cmd = [
        *snakemake_command(tmp_path, *[ROOT / c for c in configs]),
        "-n",
        "--workflow-profile",
        str(ROOT / "profiles" / "slurm"),
        *extra,
    ]
    res = run_process(cmd, capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    counted = run_process(
        [sys.executable, str(ROOT / "tests" / "slurm" / "count_jobs.py")],
        input=res.stdout + res.stderr,
        capture_output=True,
        text=True,
        check=True,
    )
    jobs, submissions = map(int, counted.stdout.split())
    return jobs, submissions


@pytest.mark.slurm
def test_profile_bundles_the_paper_config_into_few_submissions(tmp_path):
    # 2,689 jobs (1,740 alignments: TL and KEMA, 870 classifications) -> 6 data + 6 recognition
    # + 58 transfer (15 projections each: 2 alignments and 1 classification) + 1 summary.
    assert dry_run(tmp_path, "config/paper.yaml") == (2689, 71)


@pytest.mark.slurm
def test_profile_bundles_the_tiny_config(tmp_path):
    # 55 jobs: 2 data groups, 2 recognition groups, 1 transfer group (12 projections: 24
    # alignments and 12 classifications), 1 summary.
    assert dry_run(tmp_path, "config/tiny.yaml", extra=("--cores", "2")) == (55, 6)


@pytest.mark.slurm
def test_slurm_run_equals_local_run(tmp_path):
    if os.geteuid() != 0:
        skip_or_fail("needs root: runs slurmctld and slurmd as root")
    if shutil.which("slurmctld", path="/usr/sbin:" + os.environ.get("PATH", "")) is None:
        skip_or_fail("SLURM is not installed: apt-get install slurmctld slurmd slurm-client munge")
    report = tmp_path / "report.json"
    # Each snakemake run of the script is bounded (TT_SLURM_TIMEOUT); on this test's own
    # timeout the script gets SIGTERM, and its trap stops the daemons it started.
    env = dict(os.environ, PYTHON=sys.executable, TT_SLURM_REPORT=str(report), TT_SLURM_TIMEOUT="600")
    proc = subprocess.Popen(
        ["bash", str(SCRIPT), str(ROOT / "config" / "tiny.yaml"), str(CI_OVERLAY)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        start_new_session=True,
    )
    try:
        stdout, _ = proc.communicate(timeout=1500)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            stdout, _ = proc.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            stdout, _ = proc.communicate()
        pytest.fail(f"the SLURM check ran past 1500 s:\n{stdout[-4000:]}")
    res = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, "")
    out = res.stdout + res.stderr
    if res.returncode == 77:
        skip_or_fail("the SLURM check cannot run here: " + out.strip().splitlines()[-1])
    assert res.returncode == 0, f"SLURM check failed (exit {res.returncode}):\n{out[-6000:]}"
    result = json.loads(report.read_text())
    assert result["tables"] >= 5
    # Every planned submission was one sbatch call (groups bundle the 55 jobs into 6).
    assert result["slurm_submitted"] == result["planned_submissions"] < result["jobs"]

"""The HTML report renders in a real browser: tests/report/check_report.py on a tiny run.

Needs headless Chromium (Debian: ``apt-get install chromium``; measured here: about 70 s for
``apt-get update`` + install, ~290 MB installed). When Chromium is missing the test installs
it with apt-get only where that is wanted and possible: ``TOOLTRANSFER_INSTALL_CHROMIUM=1``
or a CI run (``CI`` set), as root with apt-get. Anywhere else it skips, saying how to get it.
"""

import os
import shutil
import subprocess
import sys

import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "report"))
import check_report  # noqa: E402


def _install_chromium() -> str | None:
    """apt-get install chromium when allowed here; the reason it was not, else None."""
    wanted = os.environ.get("TOOLTRANSFER_INSTALL_CHROMIUM") == "1" or bool(os.environ.get("CI"))
    if not wanted:
        return (
            "Chromium is not installed: apt-get install chromium (about 70 s), or set "
            "TOOLTRANSFER_INSTALL_CHROMIUM=1 to let this test install it"
        )
    if not shutil.which("apt-get") or os.geteuid() != 0:
        return "Chromium is not installed and apt-get cannot install it here (needs root and apt-get)"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for cmd in (["apt-get", "update"], ["apt-get", "install", "-y", "--no-install-recommends", "chromium"]):
        res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)
        if res.returncode != 0:
            return f"installing Chromium failed ({' '.join(cmd)}): {res.stderr[-500:]}"
    return None


@pytest.fixture(scope="module")
def chromium():
    binary = check_report.find_chromium()
    if binary is None:
        reason = _install_chromium()
        binary = check_report.find_chromium()
        if binary is None:
            pytest.skip(reason or "Chromium still not found after installing it")
    return binary


@pytest.mark.slow
def test_report_renders_every_table_and_figure_in_chromium(chromium, tmp_path):
    shots = tmp_path / "screenshots"
    res = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tests" / "report" / "check_report.py"),
            "--workdir",
            str(tmp_path / "run"),
            "--out",
            str(shots),
            "--chromium",
            chromium,
        ],
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONHASHSEED="0"),
    )
    assert res.returncode == 0, f"{res.stdout[-3000:]}\n{res.stderr[-6000:]}"
    for view in check_report.VIEWS:
        png = shots / f"report-{view}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert check_report._png_size(png.read_bytes())[0] >= 1000
    print(res.stdout)  # the screenshots' paths, for a person to look at (pytest -s)


def test_the_checker_fails_on_a_report_without_results(tmp_path, chromium):
    """The checks look at the rendered page: a report app with no results fails them."""
    page = tmp_path / "results" / "report.html"
    page.parent.mkdir(parents=True)
    html = (
        "<!doctype html><html><body><div id='app'><nav><ul><li><a href='#'>Workflow</a></li>"
        "</ul></nav></div></body></html>"
    )
    page.write_text(html)
    fails, _ = check_report.check(page, chromium, tmp_path)
    assert any("Figures" in f for f in fails) and any("Tables" in f for f in fails), fails

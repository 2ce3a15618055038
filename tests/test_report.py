"""The HTML report renders in a real browser: tests/report/check_report.py on a tiny run.

Needs headless Chromium (Debian: ``apt-get install chromium``, about 290 MB; ``.ci/run``
installs it). Where it is missing the tests skip, saying how to get it (in CI they fail).
Both tests are slow.
"""

import os
import sys

import pytest
from conftest import ROOT, run_process, skip_or_fail

sys.path.insert(0, str(ROOT / "tests" / "report"))
import check_report  # noqa: E402

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def chromium():
    binary = check_report.find_chromium()
    if binary is None:
        skip_or_fail("Chromium is not installed: apt-get install chromium")
    return binary


def test_report_renders_every_table_and_figure_in_chromium(chromium, tmp_path):
    shots = tmp_path / "screenshots"
    res = run_process(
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

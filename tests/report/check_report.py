#!/usr/bin/env python3
"""Check that the workflow's HTML report renders in a real browser (headless Chromium).

Snakemake's report is a JavaScript (React) application: the HTML file holds the results as
data URIs and builds the page when it runs, so a file that exists proves little. This
script:

1. builds the report of a tiny run: ``config/config.yaml`` with ``config/tiny.yaml`` layered
   on it, in a temporary ``--directory`` (or ``--workdir``), target ``report``
   (= ``snakemake --report results/report.html`` once the results exist);
2. for each check, writes a copy of the report with a small driver script appended that
   clicks through the app like a reader (menu → category → each result's info, then opens
   one result) and writes what the rendered page showed into a ``<pre id="report-check">``;
3. renders each copy in headless Chromium (``--dump-dom`` after the JavaScript ran, with a
   virtual time budget, and ``--screenshot``) and asserts that the rendered DOM lists every
   table and figure (by label and file name) with its caption from ``workflow/report/*.rst``
   and the data-provenance line; that a figure opens as a decoded image; and that a table's
   link carries exactly the table file written by the run.

Usage (from the repository root; needs ``chromium``, on Debian ``apt-get install chromium``)::

    python tests/report/check_report.py                  # temp dir, screenshots in it
    python tests/report/check_report.py --out shots/     # keep the screenshots there
    python tests/report/check_report.py --workdir /tmp/r # reuse / keep a run's folder

Exit status 0 when every check passed; otherwise the failed checks are printed. The
screenshots (``report-figures.png``: Fig. 2 opened from the Figures list;
``report-tables.png``: the Tables list with Table I's caption) are for a person to look at.
``tests/test_report.py`` runs this script.
"""

from __future__ import annotations

import argparse
import base64
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.parse
from html.parser import HTMLParser
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CAPTIONS = ROOT / "workflow" / "report"

# What the report must hold: label shown in the report -> file (under results/).
FIGURES = {
    "Fig. 2": "figures/fig2_illustrative.png",
    "Fig. 3": "figures/fig3_context_map.png",
    "features": "figures/features.png",
}
FIGURE_CAPTIONS = {"Fig. 2": "fig2_illustrative", "Fig. 3": "fig3_context_map", "features": "features"}
TABLES = ("table1_recognition", "table2_transfer", "table3_delta", "ablations", "fusion")
TABLE_FORMATS = ("csv", "md", "tex")
EXTRA_TABLES = {("delta_matrix", "csv"), ("transfer_summary", "csv")}
PROVENANCE = "Simulated data"  # every caption says so on a simulated run

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-dev-shm-usage", "--hide-scrollbars", "--no-first-run", "--mute-audio",
    "--allow-file-access-from-files",
)  # fmt: skip

# The driver appended to a copy of the report. It only clicks what a reader can click
# (menu items, the info and view buttons, breadcrumbs) and records what became visible.
DRIVER = r"""
<script>
(async function () {
  const plan = __PLAN__;
  const out = {ok: false, errors: [], menu: [], categories: {}, opened: null};
  const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
  const text = (el) => (el ? el.textContent.replace(/\s+/g, " ").trim() : "");
  async function waitFor(fn, what, ms = 5000) {
    for (let t = 0; t < ms; t += 50) { const v = fn(); if (v) return v; await sleep(50); }
    throw new Error("timed out waiting for " + what);
  }
  const nav = () => document.querySelector("#app nav");
  function clickLink(root, label) {
    const a = [...root.querySelectorAll("a")].find((x) => text(x) === label);
    if (!a) throw new Error("no link " + JSON.stringify(label) + " in the navbar");
    a.click();
  }
  const rows = () => [...nav().querySelectorAll("table tbody tr")];
  try {
    await waitFor(() => nav() && nav().querySelectorAll("li a").length, "the menu");
    out.menu = [...nav().querySelectorAll("li a")].map(text);
    for (const cat of plan.categories) {
      clickLink(nav(), cat);
      await waitFor(() => rows().length, "the " + cat + " list");
      const n = rows().length;
      const header = [...nav().querySelectorAll("table thead th")].map(text);
      const entries = [];
      for (let i = 0; i < n; i++) {
        const cells = [...rows()[i].querySelectorAll("td")].map(text).slice(0, -1);
        const links = rows()[i].querySelectorAll("td:last-child a");
        links[links.length - 1].click();  // the (i) button: the result's info
        await waitFor(() => nav().querySelector("ul .prose"), "the caption of row " + i);
        const view = nav().querySelector("ul table a");
        entries.push({
          cells: cells,
          caption: text(nav().querySelector("ul .prose")),
          info: text(nav().querySelector("ul")),
          shown: text(nav()),  // breadcrumb (the file's path) included
          view_href: view ? view.getAttribute("href") : null,
          view_download: view ? view.getAttribute("download") : null,
        });
        clickLink(nav(), cat);  // back, through the breadcrumb
        await waitFor(() => rows().length === n, "the " + cat + " list again");
      }
      out.categories[cat] = {header: header, entries: entries};
    }
    if (plan.open) {  // open one result from its list, with its view (eye) button
      clickLink(nav(), plan.open.category);
      await waitFor(() => rows().length, "the list to open from");
      const row = rows().find((r) => text(r.querySelector("td")) === plan.open.label);
      if (!row) throw new Error("no row " + plan.open.label + " in " + plan.open.category);
      row.querySelector("td:last-child a").click();
      if (plan.open.kind === "img") {
        const img = await waitFor(() => {
          const i = document.querySelector("#app img:not(nav img)");
          return i && i.complete && i.src.startsWith("data:image") ? i : null;
        }, "the opened image");
        out.opened = {kind: "img", naturalWidth: img.naturalWidth, naturalHeight: img.naturalHeight,
                      src_prefix: img.src.slice(0, 30), width: img.getBoundingClientRect().width};
      }
      if (plan.open.info) {
        row.querySelector("td:last-child a:last-child").click();
        await waitFor(() => nav().querySelector("ul .prose"), "the opened result's info");
      }
    }
    out.ok = true;
  } catch (err) {
    out.errors.push(String(err && err.stack || err));
  }
  const pre = document.createElement("pre");
  pre.id = "report-check";
  pre.style.display = "none";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
})();
</script>
"""

# The two rendered views: what the driver does in each, and the screenshot it leaves.
VIEWS = {
    "figures": {
        "categories": ["Figures"],
        "open": {"category": "Figures", "label": "Fig. 2", "kind": "img", "info": True},
    },
    "tables": {
        "categories": ["Tables"],
        "open": {"category": "Tables", "label": "table1_recognition", "kind": None, "info": True},
    },
}


# ----------------------------------------------------------------------------- building
def build_report(workdir: Path, overlay: Path, cores: int = 2) -> Path:
    """Run the tiny workflow and its ``report`` target in ``workdir``; the report's path."""
    workdir.mkdir(parents=True, exist_ok=True)
    local = workdir / overlay.name
    if overlay.resolve() != local.resolve():
        shutil.copyfile(overlay, local)
    cmd = [
        sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"),
        "--directory", str(workdir), "--configfile", str(ROOT / "config" / "config.yaml"),
        str(local), "--cores", str(cores), "report",
    ]  # fmt: skip
    env = dict(os.environ, PYTHONHASHSEED="0")
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if res.returncode != 0:
        raise SystemExit(f"snakemake report failed:\n{res.stdout[-3000:]}\n{res.stderr[-6000:]}")
    report = workdir / "results" / "report.html"
    if not report.is_file() or report.stat().st_size < 10_000:
        raise SystemExit(f"{report}: missing or too small to be a report")
    return report


def find_chromium(explicit: str | None = None) -> str | None:
    """The Chromium executable: ``explicit``, ``$CHROMIUM``, else the first one on PATH."""
    for name in (explicit, os.environ.get("CHROMIUM"), *CHROMIUM_NAMES):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


# ----------------------------------------------------------------------------- rendering
def probe_copy(report: Path, plan: dict, dest: Path) -> Path:
    """A copy of ``report`` with the driver (running ``plan``) before ``</body>``."""
    page = report.read_text(encoding="utf-8")
    cut = page.rfind("</body>")
    if cut < 0:
        raise SystemExit(f"{report}: no </body>; not an HTML page")
    driver = DRIVER.replace("__PLAN__", json.dumps(plan))
    dest.write_text(page[:cut] + driver + page[cut:], encoding="utf-8")
    return dest


def chromium(binary: str, page: Path, *args: str, timeout: int = 180) -> subprocess.CompletedProcess:
    profile = tempfile.mkdtemp(prefix="chromium-profile-")
    try:
        cmd = [binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args, page.resolve().as_uri()]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def render(binary: str, page: Path, screenshot: Path, size=(1600, 1000), budget_ms=20000):
    """The rendered DOM of ``page`` (after its JavaScript ran) and a screenshot of it."""
    common = (f"--window-size={size[0]},{size[1]}", f"--virtual-time-budget={budget_ms}")
    dom = chromium(binary, page, *common, "--dump-dom")
    if dom.returncode != 0 or "<html" not in dom.stdout:
        raise SystemExit(f"chromium --dump-dom failed ({dom.returncode}):\n{dom.stderr[-3000:]}")
    shot = chromium(binary, page, *common, f"--screenshot={screenshot.resolve()}")
    if shot.returncode != 0 or not screenshot.is_file():
        raise SystemExit(f"chromium --screenshot failed ({shot.returncode}):\n{shot.stderr[-3000:]}")
    return dom.stdout


class _Text(HTMLParser):
    """Visible-ish text of a DOM dump (script and style contents left out)."""

    def __init__(self):
        super().__init__()
        self.parts, self._skip = [], 0

    def handle_starttag(self, tag, attrs):
        self._skip += tag in ("script", "style")

    def handle_endtag(self, tag):
        self._skip -= tag in ("script", "style") and self._skip > 0

    def handle_data(self, data):
        if not self._skip:
            self.parts.append(data)


def dom_text(dom: str) -> str:
    parser = _Text()
    parser.feed(dom)
    return re.sub(r"\s+", " ", " ".join(parser.parts))


def driver_result(dom: str) -> dict:
    m = re.search(r'<pre id="report-check"[^>]*>(.*?)</pre>', dom, re.S)
    if not m:
        raise SystemExit("the driver left no result in the rendered DOM (did the app's JavaScript run?)")
    return json.loads(html.unescape(m.group(1)))


# ----------------------------------------------------------------------------- checks
def caption_lead(name: str) -> str:
    """The caption's opening words: the text of ``workflow/report/<name>.rst`` after any
    leading ``{% … %}`` statements and before its first ``{{ … }}``, as the report shows it."""
    raw = (CAPTIONS / f"{name}.rst").read_text(encoding="utf-8")
    raw = re.sub(r"\{%.*?%\}", "", raw, flags=re.S)
    lead = raw.split("{{", 1)[0]
    return " ".join(lead.split()[:5])


def provenance_of(csv: Path) -> str:
    """The config part of a table CSV's ``# provenance:`` line, e.g. ``config tiny (726e19…)``."""
    first = csv.read_text(encoding="utf-8").splitlines()[0]
    m = re.search(r"config (\S+) \((\w+)…\)", first)
    if not m:
        raise ValueError(f"{csv}: no config in its provenance line {first!r}")
    return f"config {m.group(1)} ({m.group(2)}…)"


def decode_data_uri(uri: str) -> bytes:
    head, _, data = uri.partition(",")
    if not head.startswith("data:"):
        raise ValueError(f"not a data URI: {uri[:40]}")
    return base64.b64decode(data) if head.endswith(";base64") else urllib.parse.unquote_to_bytes(data)


def check_figures(res: dict, results_dir: Path) -> list[str]:
    fails = []
    cat = res["categories"].get("Figures")
    if not cat:
        return ["no Figures category in the rendered report"]
    rows = {e["cells"][0]: e for e in cat["entries"]}
    for label, rel in FIGURES.items():
        e = rows.get(label)
        if e is None:
            fails.append(f"figure {label} ({rel}) not listed; rows: {sorted(rows)}")
            continue
        lead = caption_lead(FIGURE_CAPTIONS[label])
        if lead not in e["caption"]:
            fails.append(f"figure {label}: caption lacks {lead!r}: {e['caption'][:120]!r}")
        if PROVENANCE not in e["caption"]:
            fails.append(f"figure {label}: caption lacks the provenance {PROVENANCE!r}")
        if not (e["view_href"] or "").startswith("#"):
            fails.append(f"figure {label}: no view button")
        if f"results/{rel}" not in e["shown"]:
            fails.append(f"figure {label}: its info does not show the file results/{rel}")
    opened = res.get("opened")
    if not opened or opened.get("kind") != "img":
        fails.append("Fig. 2 did not open as an image")
    else:
        png = results_dir / FIGURES["Fig. 2"]
        want = _png_size(png.read_bytes())
        got = (opened["naturalWidth"], opened["naturalHeight"])
        if got != want:
            fails.append(f"opened Fig. 2 decodes to {got} px, the file is {want} px")
        if not opened["src_prefix"].startswith("data:image/png"):
            fails.append(f"opened Fig. 2 is not a PNG data URI: {opened['src_prefix']}")
    return fails


def check_tables(res: dict, results_dir: Path) -> list[str]:
    fails = []
    cat = res["categories"].get("Tables")
    if not cat:
        return ["no Tables category in the rendered report"]
    header = [h.lower() for h in cat["header"]]
    if header[:2] != ["table", "format"]:
        fails.append(f"Tables list header is {cat['header']}, expected table, format")
    rows = {tuple(e["cells"][:2]): e for e in cat["entries"]}
    want = {(t, f) for t in TABLES for f in TABLE_FORMATS} | EXTRA_TABLES
    if set(rows) != want:
        fails.append(f"Tables list: missing {sorted(want - set(rows))}, unexpected {sorted(set(rows) - want)}")
    for (name, fmt), e in sorted(rows.items()):
        lead = caption_lead(name)
        if lead not in e["caption"]:
            fails.append(f"table {name}.{fmt}: caption lacks {lead!r}: {e['caption'][:120]!r}")
        if PROVENANCE not in e["caption"]:
            fails.append(f"table {name}.{fmt}: caption lacks the provenance {PROVENANCE!r}")
        prov = provenance_of(results_dir / "tables" / f"{name}.csv")
        said = re.search(r"config \S+ \(\w+…\),", e["caption"])  # the caption's own sentence
        if not said or said.group(0)[:-1] != prov:
            fails.append(
                f"table {name}.{fmt}: caption says {said and said.group(0)[:-1]!r}, "
                f"the table file {prov!r} (report built from another config than the tables?)"
            )
        md = results_dir / "tables" / f"{name}.md"
        if md.exists():  # the table itself is shown in its caption (Markdown, literal)
            head = md.read_text(encoding="utf-8").split("\n\n")[1].splitlines()[0]
            if " ".join(head.split()) not in e["caption"]:
                fails.append(f"table {name}.{fmt}: its caption does not show the table ({head[:60]!r}…)")
        if f"results/tables/{name}.{fmt}" not in e["shown"]:
            fails.append(f"table {name}.{fmt}: its info does not show the file results/tables/{name}.{fmt}")
        href = e["view_href"] or ""
        try:
            body = decode_data_uri(href)
        except ValueError as err:
            fails.append(f"table {name}.{fmt}: its link does not carry the file ({err})")
            continue
        if body != (results_dir / "tables" / f"{name}.{fmt}").read_bytes():
            fails.append(f"table {name}.{fmt}: the link's content differs from results/tables/{name}.{fmt}")
        if e["view_download"] != f"{name}.{fmt}":
            fails.append(f"table {name}.{fmt}: downloads as {e['view_download']!r}")
    return fails


def _png_size(data: bytes) -> tuple[int, int]:
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def check(report: Path, binary: str, out: Path, results_dir: Path | None = None) -> tuple[list[str], dict]:
    """Render every view of ``report``; the failed checks and the screenshots' paths.
    ``results_dir``: the run's ``results/`` (default: the report's folder)."""
    results_dir = results_dir or report.parent
    fails, shots = [], {}
    for view, plan in VIEWS.items():
        page = probe_copy(report, plan, out / f"report-{view}.html")
        shot = out / f"report-{view}.png"
        dom = render(binary, page, shot)
        res = driver_result(dom)
        (out / f"report-{view}.json").write_text(json.dumps(res, indent=1))
        shots[view] = shot
        if not res["ok"]:
            fails += [f"{view}: driver error: {e}" for e in res["errors"]]
            continue
        for item in ("Figures", "Tables"):
            if item not in res["menu"]:
                fails.append(f"{view}: menu lacks {item!r}: {res['menu']}")
        text = dom_text(dom)
        if view == "figures":
            fails += check_figures(res, results_dir)
        else:
            fails += check_tables(res, results_dir)
            lead = caption_lead("table1_recognition")
            if lead not in text:
                fails.append(f"{view}: Table I's caption {lead!r} is not shown after opening it")
        if shot.stat().st_size < 20_000:
            fails.append(f"{view}: screenshot {shot} is suspiciously small (blank page?)")
    return fails, shots


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workdir", type=Path, help="run folder (default: a temporary one)")
    ap.add_argument("--out", type=Path, help="where the screenshots go (default: <workdir>/report-check)")
    ap.add_argument(
        "--config",
        type=Path,
        default=ROOT / "config" / "tiny.yaml",
        help="config overlay on config/config.yaml (default: config/tiny.yaml)",
    )
    ap.add_argument("--report", type=Path, help="check this report.html instead of building one")
    ap.add_argument("--results", type=Path, help="the run's results/ folder (default: the report's folder)")
    ap.add_argument("--chromium", help="Chromium executable (default: $CHROMIUM or on PATH)")
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args(argv)

    binary = find_chromium(args.chromium)
    if binary is None:
        print("no Chromium found (Debian: apt-get install chromium)", file=sys.stderr)
        return 2
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="report-check-"))
    report = args.report or build_report(workdir, args.config, args.cores)
    out = args.out or workdir / "report-check"
    out.mkdir(parents=True, exist_ok=True)
    fails, shots = check(report, binary, out, args.results)
    for view, shot in shots.items():
        print(f"screenshot ({view}): {shot}")
    if fails:
        print(f"{len(fails)} check(s) failed:", *fails, sep="\n  ", file=sys.stderr)
        return 1
    print(f"report OK: {report} renders with every table and figure listed and captioned")
    return 0


if __name__ == "__main__":
    sys.exit(main())

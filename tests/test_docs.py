"""The documentation is in the repository, and every repository file that code or docs cite exists.

A citation is: a Markdown link or image (``[text](target)``, ``src="target"``) in a ``.md``
file, resolved from that file's folder; any ``name.md`` anywhere, resolved from the citing
file's folder or the repository root; and any path that starts with one of the repository's
own folders (``workflow/``, ``tests/``, ``config/``, ``docs/``, ``profiles/``, ``envs/``,
``.ci/``; ``tooltransfer/`` is the package under ``workflow/``). Paths with a placeholder
(``<tool>``, ``{tool}``, ``*``) and the run's outputs (``results/``, ``logs/``, …) are not
files of the repository and are not checked, nor is a name alone in a string literal
(``tmp_path / "t3.md"`` names a file that code writes). This file's own examples are not
citations either.
"""

import re
from pathlib import Path

import pytest
from conftest import ROOT, run_process

#: the documentation the README points to, each in its own words
DOCS = (
    "docs/protocol.md",
    "docs/kema.md",
    "docs/data.md",
    "docs/performance.md",
    "docs/reproducibility.md",
    "docs/cluster.md",
    "docs/troubleshooting.md",
)
TEXT_SUFFIXES = {".py", ".smk", ".md", ".yaml", ".yml", ".toml", ".sh", ".rst", ".txt", ".cfg"}
TEXT_NAMES = {"Snakefile", "run"}
FOLDERS = ("workflow", "tests", "config", "docs", "profiles", "envs", ".ci")

_URL = re.compile(r"\b[a-z][a-z0-9+.-]*://\S+")
_MD_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)|\bsrc=\"([^\"]+)\"")
_MD_NAME = re.compile(r"(?<![\w/.-])((?:[\w.-]+/)*[\w.-]+\.md)\b")
_REPO_PATH = re.compile(rf"(?<![\w/.~$-])((?:{'|'.join(re.escape(f) for f in FOLDERS)}|tooltransfer)/[\w./-]*)")
_PLACEHOLDER = re.compile(r"[<{*…\[]")
OUTPUTS = ("results/", "resources/", "logs/", "benchmarks/", ".snakemake/")


def tracked_text_files() -> list[Path]:
    """The repository's text files (``git ls-files`` plus untracked, not ignored)."""
    res = run_process(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    files = [ROOT / line for line in res.stdout.splitlines()]
    here = Path(__file__).resolve()
    return [f for f in files if f.is_file() and (f.suffix in TEXT_SUFFIXES or f.name in TEXT_NAMES) and f != here]


def _quoted(line: str, m: re.Match) -> bool:
    before, after = line[m.start() - 1 : m.start()], line[m.end() : m.end() + 1]
    return before in ("'", '"') and after == before


def citations(path: Path, text: str):
    """(line number, cited path, candidate locations) of each citation in ``text``, once per line."""
    for n, line in enumerate(text.splitlines(), 1):
        line = _URL.sub(" ", line)
        found = {}
        if path.suffix == ".md":
            for m in _MD_LINK.finditer(line):
                target = (m.group(1) or m.group(2)).split("#")[0]
                if target and not target.startswith("mailto:"):
                    found.setdefault(target, [path.parent / target])
        for m in _MD_NAME.finditer(line):
            if not m.group(1).startswith(OUTPUTS) and not _quoted(line, m):
                found.setdefault(m.group(1), [path.parent / m.group(1), ROOT / m.group(1)])
        for m in _REPO_PATH.finditer(line):
            cited = m.group(1).rstrip(".,:;")
            rest = line[m.end() : m.end() + 1]
            if _PLACEHOLDER.search(cited) or _PLACEHOLDER.match(rest) or cited.endswith("/."):
                continue
            base = ROOT / "workflow" if cited.startswith("tooltransfer/") else ROOT
            found.setdefault(cited, [base / cited])
        for cited, where in found.items():
            yield n, cited, where


def test_every_doc_the_readme_points_to_exists_and_is_linked():
    missing = [d for d in DOCS if not (ROOT / d).is_file()]
    assert not missing, f"missing documentation: {missing}"
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    unlinked = [d for d in DOCS if f"({d})" not in readme]
    assert not unlinked, f"README.md does not link {unlinked}"


def test_every_cited_repository_file_exists():
    broken = []
    for path in tracked_text_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for n, cited, where in citations(path, text):
            if not any(p.exists() for p in where):
                broken.append(f"{path.relative_to(ROOT)}:{n}: {cited}")
    assert not broken, "cited files that are not in the repository:\n" + "\n".join(broken)


@pytest.mark.parametrize(
    "text, cited",
    [
        ("see [the protocol](docs/protocol.md#folds)", ["docs/protocol.md"]),
        ("decided in the config (protocol.md)", ["protocol.md"]),
        ("rule files under workflow/rules/transfer.smk, and workflow/rules/*.smk", ["workflow/rules/transfer.smk"]),
        ("results/tables/ablations.md and https://example.org/docs/x.md", []),
        ('write_table(md=tmp_path / "t3.md")', []),
        ("the package (tooltransfer/io/locks.py).", ["tooltransfer/io/locks.py"]),
    ],
)
def test_citations_are_found(text, cited):
    assert [c for _, c, _ in citations(ROOT / "docs" / "x.md", text)] == cited


def test_a_citation_of_a_missing_file_is_reported():
    [(_, cited, where)] = list(citations(ROOT / "workflow" / "tooltransfer" / "x.py", '"""A port (kema.md)."""'))
    assert cited == "kema.md" and not any(p.exists() for p in where)  # bare name: not beside the code

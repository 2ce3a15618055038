#!/usr/bin/env python3
"""Copy a finished run's figures into ``docs/figures/`` for the README to show inline.

``results/`` is not tracked in git, so the README embeds copies kept in ``docs/figures/``.
After a default run (``snakemake --cores 2``), from the repository root::

    python docs/update_figures.py            # results/figures/*.png -> docs/figures/

It copies ``fig2_illustrative.png``, ``fig3_context_map.png`` and ``features.png`` and writes
``docs/figures/PROVENANCE.txt`` (the run's provenance line, from its tables, and the git
commit of the checkout). It refuses a run whose tables do not say ``config default``, so
the README's figures always match its tables, unless ``--any-config`` is given.
No Snakemake needed; standard library only.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ("fig2_illustrative.png", "fig3_context_map.png", "features.png")


def run_provenance(results: Path) -> str:
    """The ``# provenance:`` line of the run's Table II CSV (without the prefix)."""
    csv = results / "tables" / "table2_transfer.csv"
    try:
        first = csv.read_text(encoding="utf-8").splitlines()[0]
    except (OSError, IndexError):
        raise SystemExit(f"{csv}: missing or empty; finish the run first") from None
    if not first.startswith("# provenance:"):
        raise SystemExit(f"{csv}: no provenance line")
    return first.removeprefix("# provenance:").strip()


def _shown(path: Path) -> str:
    path = path.resolve()
    # a run outside the checkout (a fresh export) is named by the commit alone: no outside path
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else "a run outside the checkout"


def git_commit() -> str:
    res = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=ROOT, capture_output=True, text=True)
    return res.stdout.strip() or "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=ROOT / "results", help="the run's results folder")
    ap.add_argument("--dest", type=Path, default=ROOT / "docs" / "figures")
    ap.add_argument("--any-config", action="store_true", help="accept a run of another config")
    args = ap.parse_args(argv)

    prov = run_provenance(args.results)
    if not args.any_config and not re.search(r"config default \(", prov):
        raise SystemExit(f"the run's tables say {prov!r}, not config default (use --any-config)")
    missing = [f for f in FIGURES if not (args.results / "figures" / f).is_file()]
    if missing:
        raise SystemExit(f"missing in {args.results / 'figures'}: {', '.join(missing)}")
    commit = git_commit()  # before the copies make the checkout dirty
    args.dest.mkdir(parents=True, exist_ok=True)
    for name in FIGURES:
        shutil.copyfile(args.results / "figures" / name, args.dest / name)
    (args.dest / "PROVENANCE.txt").write_text(
        f"{prov}\ncopied from {_shown(args.results)} at commit {commit} by docs/update_figures.py\n",
        encoding="utf-8",
    )
    print(f"copied {', '.join(FIGURES)} to {args.dest} ({prov})")
    return 0


if __name__ == "__main__":
    sys.exit(main())

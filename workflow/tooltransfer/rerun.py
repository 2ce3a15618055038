"""Rerun an unpacked archive (:mod:`tooltransfer.archive`) and compare its tables and figures.

``python -m tooltransfer.rerun ARCHIVE WORKDIR [--cores N]``: ``ARCHIVE`` is the unpacked
archive's folder (or the ``.tar.gz`` itself, unpacked beside ``WORKDIR`` first); the archived
workflow (``source/``) runs with the archived config files and ``--config`` values in the new
directory ``WORKDIR``; then every archived table and figure is compared byte for byte with
the rerun's. Prints the first difference and exits 1 if any, else exits 0.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
from pathlib import Path

from .archive import config_arguments
from .digests import TABLES_AND_FIGURES, differences, digests, first_difference


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ValueError(f"{path}: cannot read ({err}); is this an unpacked archive?") from None


def command(archive, workdir, cores: int = 2) -> list[str]:
    """The Snakemake command that reruns the unpacked ``archive`` in ``workdir``."""
    archive = Path(archive).resolve()
    manifest = _read_json(archive / "MANIFEST.json")
    overrides = _read_json(archive / "run" / "overrides.json")
    configs = [str(archive / c) for c in manifest.get("configfiles", [])]
    if not configs:
        raise ValueError(f"{archive}/MANIFEST.json: no config files recorded (an archive made before reruns were)")
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(archive / "source" / "Snakefile")]
    cmd += ["--directory", str(Path(workdir).resolve()), "--cores", str(cores), "--configfile", *configs]
    if overrides:
        cmd += ["--config", *config_arguments(overrides)]
    return cmd


def check_config(archive) -> str:
    """Refuse, in one line, a rerun whose resolved config (its hash) is not the archived run's:
    the archived config files layered in order, the ``--config`` values over them, resolved as
    the Snakefile resolves them. Returns the hash."""
    from .plan import layered_config, resolve_config
    from .provenance import config_sha256

    archive = Path(archive).resolve()
    manifest = _read_json(archive / "MANIFEST.json")
    files = [archive / rel for rel in manifest.get("configfiles", [])]
    config = layered_config(files, _read_json(archive / "run" / "overrides.json"))
    digest = config_sha256(resolve_config(config))
    expected = (manifest.get("provenance") or {}).get("config_sha256")
    if digest != expected:
        raise ValueError(
            f"{archive}: its config files and --config values give config {digest}, not the archived run's "
            f"{expected} (MANIFEST.json): run/config or run/overrides.json changed since it was archived"
        )
    return digest


def compare(archive, workdir) -> list[str]:
    """One line per archived table or figure that the rerun in ``workdir`` lacks or made otherwise
    (the first difference of each); empty if every one is the same, byte for byte."""
    expected = digests(archive, TABLES_AND_FIGURES)
    if not expected:
        raise ValueError(f"{archive}: no tables or figures under results/")
    actual = {k: v for k, v in digests(workdir, TABLES_AND_FIGURES).items() if k in expected}
    out = []
    for line in differences(expected, actual):
        kind, _, rel = line.partition(": ")
        out.append(first_difference(Path(archive) / rel, Path(workdir) / rel) if kind == "differs" else line)
    return out


def _unpack(path: Path, into: Path) -> Path:
    """Unpack the archive ``path`` into ``into``; its one top folder."""
    with tarfile.open(path) as tar:
        names = {m.name.split("/")[0] for m in tar.getmembers()}
        if len(names) != 1:
            raise ValueError(f"{path}: not one top folder ({len(names)})")
        tar.extractall(into, filter="data")
    return into / names.pop()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tooltransfer.rerun", description=__doc__.splitlines()[0])
    ap.add_argument("archive", type=Path, help="the unpacked archive's folder, or its .tar.gz")
    ap.add_argument("workdir", type=Path, help="a new directory for the rerun")
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args(argv)
    workdir = args.workdir.resolve()
    if workdir.exists() and any(workdir.iterdir()):
        print(f"ERROR: {workdir} is not empty; rerun into a new directory", file=sys.stderr)
        return 2
    try:
        archive = args.archive.resolve()
        if archive.is_file():
            archive = _unpack(archive, workdir.parent / f"{workdir.name}.archive")
        cmd = command(archive, workdir, args.cores)
        check_config(archive)
    except (OSError, ValueError, tarfile.TarError) as err:
        print(f"ERROR: {err}", file=sys.stderr)
        return 2
    try:
        workdir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        print(f"ERROR: {workdir}: cannot create it ({err.strerror or err})", file=sys.stderr)
        return 2
    source = str(archive / "source" / "workflow")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (source, os.environ.get("PYTHONPATH")) if p))
    print("rerun:", " ".join(cmd), flush=True)
    res = subprocess.run(cmd, env=env)
    if res.returncode != 0:
        print(f"ERROR: the rerun failed (exit {res.returncode})", file=sys.stderr)
        return 1
    diffs = compare(archive, workdir)
    if diffs:
        print(f"DIFFERENT: {len(diffs)} of the archived tables and figures; first: {diffs[0]}")
        return 1
    n = len(digests(archive, TABLES_AND_FIGURES))
    print(f"IDENTICAL: all {n} archived tables and figures, byte for byte")
    return 0


if __name__ == "__main__":
    sys.exit(main())

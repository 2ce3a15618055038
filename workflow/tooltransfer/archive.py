"""Reproducibility archive: results, the source that made them, the config files, package
versions, input checksums, the arithmetic, and how to rerun it.

Layout under the archive's one top folder:

* ``results/…``: the run's tables, figures and result files, as the run wrote them;
* ``source/…``: the workflow as it ran (Snakefile, workflow/, config/, envs/, profiles/,
  pyproject.toml, README.md, docs/): no clone needed to rerun it;
* ``run/config/<name>``: every config file the run was given, in order, by its original name;
  ``run/overrides.json``: its ``--config`` values;
* ``config.resolved.json``, ``packages.txt``, ``inputs.sha256``, ``MANIFEST.json`` (provenance,
  arithmetic, code version, config files, overrides) and ``<archive>/RERUN.md`` (the commands).

:func:`tooltransfer.rerun` reruns an unpacked archive and compares its tables and figures.
"""

from __future__ import annotations

import importlib.metadata
import io
import json
import shlex
import subprocess
import tarfile
import time
from pathlib import Path

from .code import code_digest
from .io.atomic import atomic_path
from .io.fingerprint import sha256_file


def package_versions() -> str:
    """``name==version`` of every installed distribution, sorted (like ``pip freeze``)."""
    seen = {}
    for dist in importlib.metadata.distributions():
        name = dist.metadata["Name"]
        if name:
            seen.setdefault(name.lower(), f"{name}=={dist.version}")
    return "\n".join(seen[k] for k in sorted(seen)) + "\n"


def code_version(repo) -> dict:
    """Git commit of ``repo`` and whether its work tree differs from it (``None`` outside git)."""

    def git(*args):
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, check=True).stdout

    try:
        commit = git("rev-parse", "HEAD").strip()
        dirty = bool(git("status", "--porcelain", "--untracked-files=no").strip())
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit, "dirty": dirty}


def _add_bytes(tar, name: str, data: bytes, mtime: float):
    info = tarfile.TarInfo(name)
    info.size = len(data)
    info.mtime = int(mtime)
    tar.addfile(info, io.BytesIO(data))


#: what ``source/`` holds: the paths of the workflow (folders walked) under its base directory
SOURCE_PATHS = ("Snakefile", "pyproject.toml", "README.md", "workflow", "config", "envs", "profiles", "docs")
#: never archived as source: caches and build products
_SKIP_PARTS = ("__pycache__", ".snakemake")


def source_files(basedir) -> list[str]:
    """The workflow's files under ``basedir`` (:data:`SOURCE_PATHS`), relative, sorted."""
    base = Path(basedir)
    out = []
    for name in SOURCE_PATHS:
        p = base / name
        if p.is_file():
            out.append(name)
        elif p.is_dir():
            for f in p.rglob("*"):
                rel = f.relative_to(base)
                if f.is_file() and not any(part in _SKIP_PARTS or part.endswith(".egg-info") for part in rel.parts):
                    out.append(rel.as_posix())
    return sorted(out)


def run_config_names(configfiles) -> list[str]:
    """``run/config/<name>`` of each config file, by its original name; of two files of one name,
    the later ones are numbered by position (``run/config/2-config.yaml``)."""
    names = [Path(str(f)).name for f in configfiles]
    return [f"run/config/{n}" if n not in names[:i] else f"run/config/{i + 1}-{n}" for i, n in enumerate(names)]


def config_arguments(overrides: dict) -> list[str]:
    """Snakemake's ``--config`` arguments that give ``overrides`` again (one ``key=<JSON>`` per key)."""
    return [f"{k}={json.dumps(v, sort_keys=True)}" for k, v in sorted(overrides.items())]


def rerun_text(prefix: str, configs: list[str], overrides: dict) -> str:
    """The archive's ``<archive>/RERUN.md``: how to rerun the unpacked archive ``prefix`` and
    compare its tables and figures."""
    command = ["snakemake", "--cores", "2", "--snakefile", "source/Snakefile", "--configfile", *configs]
    if overrides:
        command += ["--config", *config_arguments(overrides)]
    return f"""# Rerunning this archive

The results under `results/` were made by the workflow in `source/` with the config files in
`run/config/` (in this order) and the `--config` values in `run/overrides.json`. The
arithmetic they were computed in is in `MANIFEST.json` (`arithmetic`).

One command reruns it in a new directory and compares every table and figure, byte for byte,
with the archived ones (it prints the first difference and exits 1 if any):

```bash
tar -xzf {prefix}.tar.gz
pip install torch==2.13.0 && pip install -e {prefix}/source   # once, where it is not installed
python -m tooltransfer.rerun {prefix} rerun-{prefix}
```

By hand, from inside `{prefix}/` (the results land in the current directory):

```bash
PYTHONPATH=source/workflow {shlex.join(command)}
```

Input data other than the simulator's are not in the archive: put them where `inputs.sha256`
lists them (paths as the run saw them) before rerunning.
"""


def write_archive(
    output,
    result_files,
    input_files,
    config: dict,
    provenance: dict,
    repo,
    prefix: str,
    *,
    configfiles=(),
    overrides=None,
    arithmetic=None,
):
    """Write the .tar.gz archive at ``output`` (atomically); returns its manifest dict.

    ``repo``: the workflow's base directory (its source is archived, its git commit recorded);
    ``configfiles``/``overrides``: the run's config files and ``--config`` values;
    ``arithmetic``: the results' one arithmetic entry.
    """
    now = time.time()
    overrides = dict(overrides or {})
    configs = run_config_names(configfiles)
    inputs = {str(p): sha256_file(p) for p in input_files}
    manifest = {
        "provenance": provenance,
        "arithmetic": arithmetic,
        "code": {**code_version(repo), "sha256": code_digest(repo)},
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(now)),
        "configfiles": configs,
        "overrides": overrides,
        "results": sorted(str(p) for p in result_files),
        "n_input_files": len(inputs),
    }
    with atomic_path(output, suffix=".tmp") as tmp, tarfile.open(tmp, "w:gz") as tar:
        for p in sorted(map(str, result_files)):
            tar.add(p, arcname=f"{prefix}/{p}", recursive=False)
        for rel in source_files(repo):
            tar.add(Path(repo) / rel, arcname=f"{prefix}/source/{rel}", recursive=False)
        for src, name in zip(configfiles, configs):
            tar.add(str(src), arcname=f"{prefix}/{name}", recursive=False)
        _add_bytes(tar, f"{prefix}/run/overrides.json", json.dumps(overrides, indent=1, sort_keys=True).encode(), now)
        _add_bytes(tar, f"{prefix}/config.resolved.json", json.dumps(config, indent=1, sort_keys=True).encode(), now)
        _add_bytes(tar, f"{prefix}/packages.txt", package_versions().encode(), now)
        _add_bytes(
            tar, f"{prefix}/inputs.sha256", "".join(f"{h}  {p}\n" for p, h in sorted(inputs.items())).encode(), now
        )
        _add_bytes(tar, f"{prefix}/MANIFEST.json", json.dumps(manifest, indent=1).encode(), now)
        _add_bytes(tar, f"{prefix}/RERUN.md", rerun_text(prefix, configs, overrides).encode(), now)
    return manifest

"""Reproducibility archive: results, resolved config, package versions, input checksums, code version."""

from __future__ import annotations

import hashlib
import importlib.metadata
import io
import json
import subprocess
import tarfile
import time

from .io.atomic import atomic_path


def sha256_file(path, chunk: int = 1 << 20) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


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


def write_archive(output, result_files, input_files, config: dict, provenance: dict, repo, prefix: str):
    """Write the .tar.gz archive at ``output`` (atomically); returns its manifest dict."""
    now = time.time()
    inputs = {str(p): sha256_file(p) for p in input_files}
    manifest = {
        "provenance": provenance,
        "code": code_version(repo),
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(now)),
        "results": sorted(str(p) for p in result_files),
        "n_input_files": len(inputs),
    }
    with atomic_path(output, suffix=".tmp") as tmp, tarfile.open(tmp, "w:gz") as tar:
        for p in sorted(map(str, result_files)):
            tar.add(p, arcname=f"{prefix}/{p}", recursive=False)
        _add_bytes(tar, f"{prefix}/config.resolved.json", json.dumps(config, indent=1, sort_keys=True).encode(), now)
        _add_bytes(tar, f"{prefix}/packages.txt", package_versions().encode(), now)
        _add_bytes(
            tar, f"{prefix}/inputs.sha256", "".join(f"{h}  {p}\n" for p, h in sorted(inputs.items())).encode(), now
        )
        _add_bytes(tar, f"{prefix}/MANIFEST.json", json.dumps(manifest, indent=1).encode(), now)
    return manifest

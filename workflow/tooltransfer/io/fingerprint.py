"""Content fingerprints of input files, cheap where a file is unchanged.

A fingerprint is the sha256 of the file's bytes. It is kept in a small JSON cache keyed by the
file's path and its ``(device, inode, size, mtime_ns, ctime_ns)``: while all five are unchanged
the cached digest is returned (one ``stat``); any change, an older modification time set by
``cp -p`` or ``rsync -a`` included (the kernel sets ``ctime`` on every write and every
``utime``, and no user can set it back), hashes the file again. The workflow hands the
fingerprint of its input archive or pickle to the jobs that read it as a parameter, so a
change of content replans them whatever the file's modification time says.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from pathlib import Path


def sha256_file(path, chunk: int = 1 << 20) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


def _stat_key(st: os.stat_result) -> list:
    return [st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns]


def _read_cache(cache: Path) -> dict:
    with contextlib.suppress(OSError, ValueError):
        data = json.loads(cache.read_text())
        if isinstance(data, dict):
            return data
    return {}  # missing or unreadable: a cache only, rebuilt


def fingerprint(path, cache) -> str:
    """sha256 of ``path``'s content, from the JSON ``cache`` while the file's stat is unchanged.

    The cache is updated (atomically) when the file was hashed; an unreadable cache is rebuilt.
    """
    return fingerprints([path], cache)[0]


def fingerprints(paths, cache) -> list[str]:
    """:func:`fingerprint` of each of ``paths``, reading and writing the cache once."""
    cache = Path(cache)
    entries = _read_cache(cache)
    out, new = [], {}
    for path in map(Path, paths):
        key = str(path.resolve())
        st = os.stat(path)
        hit = entries.get(key)
        if isinstance(hit, dict) and hit.get("stat") == _stat_key(st) and isinstance(hit.get("sha256"), str):
            out.append(hit["sha256"])
            continue
        digest = sha256_file(path)
        if _stat_key(os.stat(path)) == _stat_key(st):  # not written to while it was hashed
            new[key] = {"stat": _stat_key(st), "sha256": digest}
        out.append(digest)
    if new:
        entries = _read_cache(cache)  # another run may have added entries meanwhile
        entries.update(new)
        _write_cache(cache, entries)
    return out


def tree_digest(root, paths, cache) -> str:
    """One sha256 over ``paths`` (files under ``root``): their relative names and contents."""
    import hashlib

    root = Path(root)
    h = hashlib.sha256()
    pairs = sorted(zip((Path(p).relative_to(root).as_posix() for p in paths), fingerprints(paths, cache)))
    for rel, digest in pairs:
        h.update(f"{rel}\0{digest}\n".encode())
    return h.hexdigest()


def _write_cache(cache: Path, entries: dict) -> None:
    """Replace the cache (a temporary file renamed: readers see the old or the new one). Not a
    run's output, so not fenced: a job of any run may update it; a failure only costs a hash."""
    import tempfile

    with contextlib.suppress(OSError):
        cache.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{cache.name}.", suffix=".tmp", dir=cache.parent)
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(json.dumps(entries, indent=1, sort_keys=True) + "\n")
            os.replace(tmp, cache)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise

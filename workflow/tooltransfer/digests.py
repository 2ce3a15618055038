"""Content digests of a run's results: what "the same results" means, file by file.

A file's digest is the sha256 of its bytes, except that the ``machine`` and ``code`` entries
a result JSON file or an npz records (the CPU model, its ISA level, the job's threads:
:mod:`tooltransfer.arithmetic`; the digest of the code that made it: :mod:`tooltransfer.code`)
are left out: two machines that computed the same bits differ only there, and a change of
code that changes no bit is no change of results. Arrays of an npz enter with their name, dtype and shape; its write digest
(:data:`tooltransfer.io.results.DIGEST`, a function of the other entries, the machine's
included) is left out with it.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from .io.results import DIGEST

#: the results a digest covers (globs under the run's directory)
RESULT_GLOBS = (
    "results/features/**/*.npz",
    "results/recognition/**/*.json",
    "results/recognition/**/*.npz",
    "results/latent/**/*.npz",
    "results/transfer/**/*.json",
    "results/multi_source/**/*.json",
    "results/curve/**/*.json",
    "results/tables/*",
    "results/figures/*",
)
#: what an archive's rerun compares byte for byte
TABLES_AND_FIGURES = ("results/tables/*", "results/figures/*")
MACHINE = "machine"
#: the entries a digest leaves out
LEFT_OUT = (MACHINE, "code")


def _without_machine(text: str, where) -> bytes:
    try:
        data = json.loads(text)
    except ValueError as err:
        raise ValueError(f"{where}: not valid JSON ({err})") from None
    if isinstance(data, dict):
        for key in LEFT_OUT:
            data.pop(key, None)
    return json.dumps(data, sort_keys=True).encode()


def canonical_bytes(path) -> bytes:
    """The bytes of ``path`` that its digest covers (see the module doc)."""
    path = Path(path)
    if path.suffix == ".json":
        return _without_machine(path.read_text(encoding="utf-8"), path)
    if path.suffix == ".npz":
        out = []
        try:
            with np.load(path, allow_pickle=False) as data:
                for name in sorted(set(data.files) - {DIGEST}):
                    a = data[name]
                    if name == "meta" or name in LEFT_OUT:
                        body = b"" if name in LEFT_OUT else _without_machine(str(a), f"{path}[meta]")
                    else:
                        body = np.ascontiguousarray(a).tobytes()
                    out.append(f"{name}|{a.dtype.str}|{a.shape}|".encode() + body)
        except (OSError, ValueError) as err:
            raise ValueError(f"{path}: cannot read npz ({err})") from None
        return b"\0".join(out)
    return path.read_bytes()


def digest(path) -> str:
    """Hex sha256 of :func:`canonical_bytes`."""
    return hashlib.sha256(canonical_bytes(path)).hexdigest()


def result_files(root, globs=RESULT_GLOBS) -> list[str]:
    """The files under ``root`` that ``globs`` match, as sorted paths relative to ``root``."""
    root = Path(root)
    found = {p.relative_to(root).as_posix() for g in globs for p in root.glob(g) if p.is_file()}
    return sorted(found)


def digests(root, globs=RESULT_GLOBS) -> dict[str, str]:
    """``{relative path: digest}`` of every result file under ``root`` that ``globs`` match."""
    return {rel: digest(Path(root) / rel) for rel in result_files(root, globs)}


def differences(expected: dict, actual: dict) -> list[str]:
    """One line per file that is missing, extra or different between two :func:`digests` dicts."""
    out = [f"missing: {k}" for k in sorted(set(expected) - set(actual))]
    out += [f"not expected: {k}" for k in sorted(set(actual) - set(expected))]
    out += [f"differs: {k}" for k in sorted(set(expected) & set(actual)) if expected[k] != actual[k]]
    return out


def first_difference(expected, actual) -> str | None:
    """Where two files' :func:`canonical_bytes` first differ (a line of text, else a byte offset); None if equal."""
    a, b = canonical_bytes(expected), canonical_bytes(actual)
    if a == b:
        return None
    try:
        la, lb = a.decode("utf-8").splitlines(), b.decode("utf-8").splitlines()
    except UnicodeDecodeError:
        i = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
        return f"{actual}: byte {i} differs from {expected} ({len(b)} vs {len(a)} bytes)"
    for i, (x, y) in enumerate(zip(la, lb), start=1):
        if x != y:
            return f"{actual}: line {i} is {y[:200]!r}, {expected} has {x[:200]!r}"
    return f"{actual}: {len(lb)} lines, {expected} has {len(la)}"

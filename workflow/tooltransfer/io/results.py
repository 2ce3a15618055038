"""JSON and npz result files (written atomically)."""

from __future__ import annotations

import contextlib
import json

import numpy as np

from .atomic import atomic_path, write_text


def _plain(obj):
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def write_json(path, obj) -> None:
    """Write ``obj`` as JSON (numpy scalars and arrays converted), atomically."""
    write_text(path, json.dumps(obj, indent=1, default=_plain) + "\n")


def read_json(path):
    """Read a JSON file; an unreadable file or invalid JSON is a ValueError naming the file."""
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as err:
        raise ValueError(f"{path}: cannot read ({err.strerror or err})") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not valid JSON ({err.msg} at line {err.lineno})") from None


#: the entry of an .npz holding the sha256 of its other arrays (:func:`arrays_digest`)
DIGEST = "sha256"


class DigestMismatch(ValueError):
    """An .npz whose arrays are not those its writer recorded (altered, or cut and padded)."""


def arrays_digest(arrays: dict) -> str:
    """sha256 of named arrays: every name, dtype, shape and byte, in name order."""
    import hashlib

    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_npz(path, **arrays) -> None:
    """Write arrays to an uncompressed .npz, atomically (no pickled objects), with their
    :func:`arrays_digest` as the entry :data:`DIGEST`."""
    if DIGEST in arrays:
        raise ValueError(f"{path}: {DIGEST!r} is the digest's entry, not an array's name")
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays, **{DIGEST: np.array(arrays_digest(arrays))})


def read_npz(path, require_digest: bool = False) -> dict:
    """Read an .npz written by :func:`write_npz` (object arrays refused), its digest checked.

    ValueError naming the file for an unreadable or truncated file; :class:`DigestMismatch`
    where the arrays are not those written (or, with ``require_digest``, no digest is there).
    """
    import zipfile

    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise ValueError(f"{path}: not found") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise ValueError(f"{path}: not a readable .npz file ({' '.join(str(err).split())})") from None
    recorded = arrays.pop(DIGEST, None)
    if recorded is None:
        if require_digest:
            raise DigestMismatch(f"{path}: no {DIGEST!r} entry: not written by this workflow's step")
        return arrays
    actual = arrays_digest(arrays)
    if str(recorded) != actual:
        raise DigestMismatch(f"{path}: content differs from what its job wrote (sha256 {actual}, recorded {recorded})")
    return arrays


def read_intermediate(path) -> dict:
    """:func:`read_npz` of a cached intermediate (latent rows): a file whose arrays are not
    those its job wrote is removed, so that the next run plans its job again, and refused."""
    import os

    try:
        return read_npz(path, require_digest=True)
    except DigestMismatch as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
        raise DigestMismatch(f"{err}; removed: the next run recomputes it") from None

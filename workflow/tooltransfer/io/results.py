"""JSON and npz result files (written atomically)."""

from __future__ import annotations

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


def write_npz(path, **arrays) -> None:
    """Write arrays to an uncompressed .npz, atomically (no pickled objects)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)


def read_npz(path) -> dict:
    """Read an .npz written by :func:`write_npz` (object arrays refused)."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}

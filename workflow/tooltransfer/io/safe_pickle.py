"""Unpickle data files (the released ``dataset_*.bin``) without running pickled code.

Only the globals that pickles of plain containers, numpy arrays, dtypes and scalars need are
resolved; any other global (``os.system``, ``builtins.eval``, a class, ...) is refused before
it can be called.
"""

from __future__ import annotations

import builtins
import codecs
import io
import os
import pickle

import numpy as np


class UnsafePickleError(pickle.UnpicklingError):
    """A pickle references a global outside the allow-list."""


def _numpy_core(submodule: str, name: str):
    # numpy 1.x pickles say numpy.core.*, numpy 2 says numpy._core.*; both resolve here
    # without importing the deprecated numpy.core alias
    import importlib

    return getattr(importlib.import_module(f"numpy._core.{submodule}"), name)


def _latin1_encode(text, encoding="latin1", errors="strict"):
    """``_codecs.encode`` as protocol-2 pickles use it for bytes (latin-1 only)."""
    if codecs.lookup(encoding).name != "iso8859-1":
        raise UnsafePickleError(f"refused _codecs.encode with encoding {encoding!r}")
    return codecs.encode(text, "latin1", errors)


_RESOLVERS = {
    ("numpy", "ndarray"): lambda: np.ndarray,
    ("numpy", "dtype"): lambda: np.dtype,
    ("_codecs", "encode"): lambda: _latin1_encode,
}
for _spelling in ("numpy.core", "numpy._core"):
    for _sub, _name in (("multiarray", "_reconstruct"), ("multiarray", "scalar"), ("numeric", "_frombuffer")):
        _RESOLVERS[(f"{_spelling}.{_sub}", _name)] = lambda s=_sub, n=_name: _numpy_core(s, n)
for _name in ("set", "frozenset", "tuple", "list", "dict", "complex", "slice", "bytearray"):
    _RESOLVERS[("builtins", _name)] = lambda n=_name: getattr(builtins, n)

#: the globals a pickle may reference, as "module.name"
ALLOWED_GLOBALS = tuple(sorted(f"{m}.{n}" for m, n in _RESOLVERS))

_PY2_MODULES = {"__builtin__": "builtins"}


class _SafeUnpickler(pickle.Unpickler):
    def __init__(self, file, name: str):
        super().__init__(file)
        self._name = name

    def find_class(self, module, name):
        module = _PY2_MODULES.get(module, module)
        resolve = _RESOLVERS.get((module, name))
        if resolve is None:
            raise UnsafePickleError(
                f"{self._name}: refused global {module}.{name} (only numpy arrays, dtypes, "
                "scalars and builtin containers may be unpickled)"
            )
        return resolve()

    def persistent_load(self, pid):
        raise UnsafePickleError(f"{self._name}: refused persistent id {pid!r}")


def safe_load(fileobj_or_path):
    """Unpickle a file (path or binary file object) that may hold only numpy data and containers.

    Raises :class:`UnsafePickleError` (a ``pickle.UnpicklingError``) naming the file and the
    refused global, and ``pickle.UnpicklingError`` naming the file if it is not a readable pickle.
    """
    if isinstance(fileobj_or_path, (str, os.PathLike)):
        name = os.fspath(fileobj_or_path)
        try:
            fh = open(name, "rb")
        except OSError as err:
            raise pickle.UnpicklingError(f"{name}: cannot open ({err.strerror or err})") from None
        with fh:
            return _load(fh, name)
    name = str(getattr(fileobj_or_path, "name", "<pickle stream>"))
    return _load(fileobj_or_path, name)


def _load(fh, name: str):
    try:
        return _SafeUnpickler(fh, name).load()
    except UnsafePickleError as err:
        if str(err).startswith(f"{name}:"):
            raise
        raise UnsafePickleError(f"{name}: {err}") from None
    except (
        pickle.UnpicklingError,
        EOFError,
        ValueError,
        TypeError,
        AttributeError,
        IndexError,
        KeyError,
        MemoryError,
        UnicodeDecodeError,
    ) as err:
        msg = " ".join(str(err).split()) or type(err).__name__
        raise pickle.UnpicklingError(f"{name}: not a readable pickle of numpy data ({msg})") from None


def safe_loads(data: bytes, name: str = "<bytes>"):
    """:func:`safe_load` of an in-memory pickle."""
    return _load(io.BytesIO(data), name)

"""Unpickle data files (the released ``dataset_*.bin``) without running pickled code.

Only the globals that pickles of plain containers, numpy arrays, dtypes and scalars need are
resolved; any other global (``os.system``, ``builtins.eval``, a class, ...) is refused before
it can be called.

What a pickle may allocate is bounded by its size: every length it declares must fit in the
file, and the calls that take a size from the file (``bytearray(n)``, ``list(x)``, numpy's
array reconstruction, ...) share a budget of :data:`ALLOCATION_FACTOR` times the file's size
plus :data:`ALLOCATION_FLOOR` bytes. Object arrays and dtypes holding Python objects are
refused (the data files never need them, and their states hold raw pointers). The loader is
the pure-Python unpickler of the standard library (``pickle._Unpickler``), because its opcode
handlers can be checked one by one: the C unpickler allocates a declared length before it
reads a byte and builds arrays from states it cannot be told to check.
"""

from __future__ import annotations

import codecs
import io
import math
import os
import pickle
import struct

import numpy as np

#: a pickle may allocate this many times its own size ...
ALLOCATION_FACTOR = 16
#: ... plus this many bytes, in all
ALLOCATION_FLOOR = 1 << 16


class UnsafePickleError(pickle.UnpicklingError):
    """A pickle asks for what is refused: a global outside the allow-list, an allocation beyond
    its budget, an object dtype."""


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


class _Budget:
    """What one pickle of ``size`` bytes may still allocate through the calls it makes."""

    def __init__(self, size: int):
        self.size = size
        self.total = ALLOCATION_FLOOR + ALLOCATION_FACTOR * size
        self.left = self.total

    def charge(self, nbytes: int, what: str) -> None:
        if nbytes > self.left:
            raise UnsafePickleError(
                f"refused {what} of {nbytes} bytes: more than a {self.size}-byte pickle may allocate "
                f"({self.total} bytes in all)"
            )
        self.left -= nbytes


#: about what CPython spends per element of a list or tuple, and of a set or dict (bytes)
_SEQUENCE_ITEM, _HASHED_ITEM = 8, 32


def _length(x, what: str) -> int:
    try:
        return len(x)
    except TypeError:
        raise UnsafePickleError(f"refused {what} of a {type(x).__name__}") from None


def _plain_dtype(dtype, what: str) -> np.dtype:
    """``np.dtype(dtype)``, refused if it holds Python objects (its data would be raw pointers)."""
    d = dtype if isinstance(dtype, np.dtype) else np.dtype(dtype)
    if d.hasobject:
        raise UnsafePickleError(f"refused {what} with dtype {d} (it holds Python objects)")
    return d


def _array_bytes(shape, dtype: np.dtype) -> int:
    dims = (shape,) if isinstance(shape, int) else tuple(shape)
    if not all(isinstance(n, int) and n >= 0 for n in dims):
        raise ValueError(f"array shape {shape!r} is not a tuple of non-negative integers")
    return math.prod(dims) * dtype.itemsize


def _resolvers(budget: _Budget) -> dict:
    """The allowed globals, as functions that charge ``budget`` for what they allocate."""
    multiarray = {n: _numpy_core("multiarray", n) for n in ("_reconstruct", "scalar")}
    frombuffer = _numpy_core("numeric", "_frombuffer")

    def ndarray(shape, dtype=float, buffer=None, offset=0, strides=None, order=None):
        d = _plain_dtype(dtype, "numpy.ndarray")
        if buffer is None:
            budget.charge(_array_bytes(shape, d), "numpy.ndarray")
        return np.ndarray(shape, d, buffer, offset, strides, order)

    def reconstruct(subtype, shape, dtype):
        if subtype is not ndarray:
            raise UnsafePickleError(f"refused numpy array reconstruction of a {type(subtype).__name__}")
        d = _plain_dtype(dtype, "numpy array reconstruction")
        budget.charge(_array_bytes(shape, d), "numpy array reconstruction")
        return multiarray["_reconstruct"](np.ndarray, shape, d)

    def dtype(obj, align=False, copy=False):
        return _plain_dtype(np.dtype(obj, align, copy), "numpy.dtype")

    def scalar(dtype, obj=None):
        d = _plain_dtype(dtype, "numpy scalar")
        budget.charge(d.itemsize, "numpy scalar")
        return multiarray["scalar"](d, obj)

    def from_buffer(buf, dtype, shape, order):
        d = _plain_dtype(dtype, "numpy array from a buffer")
        budget.charge(memoryview(buf).nbytes, "numpy array from a buffer")
        return frombuffer(buf, d, shape, order)

    def encode(text, encoding="latin1", errors="strict"):
        budget.charge(_length(text, "_codecs.encode"), "_codecs.encode")
        return _latin1_encode(text, encoding, errors)

    def byte_array(source=b"", *args):
        n = source if isinstance(source, int) else _length(source, "builtins.bytearray")
        budget.charge(n, "builtins.bytearray")
        return bytearray(source, *args)

    def container(kind, item_bytes):
        def build(iterable=()):
            budget.charge(item_bytes * _length(iterable, f"builtins.{kind.__name__}"), f"builtins.{kind.__name__}")
            return kind(iterable)

        return build

    out = {
        ("numpy", "ndarray"): ndarray,
        ("numpy", "dtype"): dtype,
        ("_codecs", "encode"): encode,
        ("builtins", "bytearray"): byte_array,
        ("builtins", "complex"): complex,
        ("builtins", "slice"): slice,
    }
    for kind, item in (
        (list, _SEQUENCE_ITEM),
        (tuple, _SEQUENCE_ITEM),
        (set, _HASHED_ITEM),
        (frozenset, _HASHED_ITEM),
        (dict, _HASHED_ITEM),
    ):
        out[("builtins", kind.__name__)] = container(kind, item)
    for spelling in ("numpy.core", "numpy._core"):
        out[(f"{spelling}.multiarray", "_reconstruct")] = reconstruct
        out[(f"{spelling}.multiarray", "scalar")] = scalar
        out[(f"{spelling}.numeric", "_frombuffer")] = from_buffer
    return out


#: the globals a pickle may reference, as "module.name"
ALLOWED_GLOBALS = tuple(sorted(f"{m}.{n}" for m, n in _resolvers(_Budget(0))))

_PY2_MODULES = {"__builtin__": "builtins"}


class _SafeUnpickler(pickle._Unpickler):  # the pure-Python unpickler: see the module doc
    def __init__(self, data: bytes, name: str):
        self.stream = io.BytesIO(data)
        super().__init__(self.stream)
        self._name = name
        self._size = len(data)
        self._budget = _Budget(len(data))
        self._globals = _resolvers(self._budget)

    def find_class(self, module, name):
        module = _PY2_MODULES.get(module, module)
        found = self._globals.get((module, name))
        if found is None:
            raise UnsafePickleError(
                f"{self._name}: refused global {module}.{name} (only numpy arrays, dtypes, "
                "scalars and builtin containers may be unpickled)"
            )
        return found

    def persistent_load(self, pid):
        raise UnsafePickleError(f"{self._name}: refused persistent id {pid!r}")

    def _load_build(self):
        state, inst = self.stack[-1], self.stack[-2]
        if isinstance(inst, np.generic):  # numpy pickles make scalars whole; no state to set
            raise UnsafePickleError(f"refused setting the state of a numpy {type(inst).__name__} scalar")
        if isinstance(inst, np.ndarray):
            self._check_array_state(state)
        pickle._Unpickler.load_build(self)
        if isinstance(inst, np.dtype) and inst.hasobject:  # its state may set the object flag
            raise UnsafePickleError(f"refused dtype {inst} (it holds Python objects)")

    def _check_array_state(self, state) -> None:
        """An array's state (version, shape, dtype, is_fortran, data): plain dtype, data charged."""
        if not isinstance(state, tuple) or len(state) not in (4, 5):
            raise ValueError("an array state must be a tuple (version, shape, dtype, is_fortran, data)")
        shape, dtype, _, data = state[-4:]
        if not isinstance(dtype, np.dtype):
            raise ValueError(f"an array state holds a {type(dtype).__name__} where a dtype belongs")
        d = _plain_dtype(dtype, "numpy array")
        self._budget.charge(max(_array_bytes(shape, d), _length(data, "numpy array")), "numpy array")

    def _load_bytearray8(self):
        (n,) = struct.unpack("<Q", self.read(8))
        if n > self._size:
            raise UnsafePickleError(f"refused BYTEARRAY8 of {n} bytes: the file holds only {self._size}")
        data = bytearray(n)
        self.readinto(data)
        self.append(data)

    dispatch = dict(pickle._Unpickler.dispatch)
    dispatch[pickle.BUILD[0]] = _load_build
    dispatch[pickle.BYTEARRAY8[0]] = _load_bytearray8


def safe_load(fileobj_or_path):
    """Unpickle a file (path or binary file object) that may hold only numpy data and containers.

    Raises :class:`UnsafePickleError` (a ``pickle.UnpicklingError``) naming the file and what
    was refused (a global outside the allow-list, an allocation beyond the file's budget, an
    object dtype), and ``pickle.UnpicklingError`` naming the file if it is not a readable pickle.
    """
    if isinstance(fileobj_or_path, (str, os.PathLike)):
        name = os.fspath(fileobj_or_path)
        try:
            with open(name, "rb") as fh:
                data = fh.read()
        except OSError as err:
            raise pickle.UnpicklingError(f"{name}: cannot open ({err.strerror or err})") from None
        return _load(data, name)
    name = str(getattr(fileobj_or_path, "name", "<pickle stream>"))
    return _load(fileobj_or_path.read(), name)


def _load(data: bytes, name: str):
    try:
        unpickler = _SafeUnpickler(data, name)
        out = unpickler.load()
        trailing = len(data) - unpickler.stream.tell()
        if trailing:  # a pickle appended to, or two files joined: not what was written
            raise pickle.UnpicklingError(f"{trailing} bytes after the pickle's end (STOP)")
        return out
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
        OverflowError,
        RecursionError,
        struct.error,
    ) as err:
        msg = " ".join(str(err).split()) or type(err).__name__
        raise pickle.UnpicklingError(f"{name}: not a readable pickle of numpy data ({msg})") from None


def safe_loads(data: bytes, name: str = "<bytes>"):
    """:func:`safe_load` of an in-memory pickle."""
    return _load(bytes(data), name)

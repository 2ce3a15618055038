"""The allow-list unpickler bounds what a pickle may allocate and never reaches raw pointers.

Each hostile file is written opcode by opcode (what a plain pickler would never write), loaded
under tracemalloc, and must be refused with one line naming the file before any large
allocation; ordinary numpy pickles of every protocol still load.
"""

import pickle
import re
import tracemalloc

import numpy as np
import pytest
from conftest import load_config

from tooltransfer.io import safe_pickle
from tooltransfer.io.safe_pickle import UnsafePickleError, safe_load, safe_loads
from tooltransfer.plan import make_plan

GiB = 1 << 30


def _global(module: str, name: str) -> bytes:
    """STACK_GLOBAL of module.name (protocol 4)."""
    return b"\x8c" + bytes([len(module)]) + module.encode() + b"\x8c" + bytes([len(name)]) + name.encode() + b"\x93"


def _int(n: int) -> bytes:
    return b"\x8a\x08" + n.to_bytes(8, "little", signed=True)  # LONG1 of 8 bytes


PROTO4, STOP, TUPLE1, TUPLE3, REDUCE, BUILD = b"\x80\x04", b".", b"\x85", b"\x87", b"R", b"b"
BYTEARRAY_1GIB = PROTO4 + _global("builtins", "bytearray") + b"J" + GiB.to_bytes(4, "little") + TUPLE1 + REDUCE + STOP
BINBYTES8_MAX = PROTO4 + b"\x8e" + (2**64 - 1).to_bytes(8, "little") + STOP


def _refused(data: bytes, tmp_path, pattern: str, error=UnsafePickleError):
    """Load ``data`` from a file: refused with one line naming it; little was allocated meanwhile."""
    path = tmp_path / "features.bin"
    path.write_bytes(data)
    tracemalloc.start()
    try:
        with pytest.raises(error) as err:
            safe_load(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    line = str(err.value)
    assert "\n" not in line
    assert re.fullmatch(rf"{re.escape(str(path))}: {pattern}", line), line
    assert peak < 4 << 20, f"{peak} bytes allocated while refusing"
    return line


def test_bytearray_of_a_size_from_the_file_is_refused(tmp_path):
    assert len(BYTEARRAY_1GIB) == 32
    line = _refused(BYTEARRAY_1GIB, tmp_path, r"refused builtins\.bytearray of 1073741824 bytes: .*")
    budget = safe_pickle.ALLOCATION_FLOOR + safe_pickle.ALLOCATION_FACTOR * 32
    assert line.endswith(f"more than a 32-byte pickle may allocate ({budget} bytes in all)")


def test_a_length_of_2_64_minus_1_is_one_line_not_an_overflow(tmp_path):
    assert len(BINBYTES8_MAX) == 12
    _refused(
        BINBYTES8_MAX,
        tmp_path,
        r"not a readable pickle of numpy data \(BINBYTES8 exceeds system's "
        r"maximum size of \d+ bytes\)",
        error=pickle.UnpicklingError,
    )


@pytest.mark.parametrize(
    "opcodes, pattern",
    [
        # a list and a set of a 64 MiB bytearray: the bytearray is already past the budget
        (
            _global("builtins", "list")
            + _global("builtins", "bytearray")
            + _int(64 << 20)
            + TUPLE1
            + REDUCE
            + TUPLE1
            + REDUCE,
            r"refused builtins\.bytearray of 67108864 bytes: .*",
        ),
        # a list of a small (allowed) bytearray: the list's own pointers are charged too
        (
            _global("builtins", "list")
            + _global("builtins", "bytearray")
            + _int(16 << 10)
            + TUPLE1
            + REDUCE
            + TUPLE1
            + REDUCE,
            r"refused builtins\.list of 131072 bytes: .*",
        ),
        (
            _global("builtins", "set")
            + _global("builtins", "bytearray")
            + _int(8 << 10)
            + TUPLE1
            + REDUCE
            + TUPLE1
            + REDUCE,
            r"refused builtins\.set of 262144 bytes: .*",
        ),
        # numpy's array reconstruction with a shape of 2**32 int8 elements
        (
            _global("numpy.core.multiarray", "_reconstruct")
            + _global("numpy", "ndarray")
            + _int(1 << 32)
            + TUPLE1
            + b"C\x01b"
            + TUPLE3
            + REDUCE,
            r"refused numpy array reconstruction of 4294967296 bytes: .*",
        ),
        # numpy.ndarray called directly (no numpy pickle does that)
        (
            _global("numpy", "ndarray") + _int(1 << 30) + TUPLE1 + TUPLE1 + REDUCE,
            r"refused numpy\.ndarray of 8589934592 bytes: .*",
        ),
        # a BYTEARRAY8 declaring a terabyte: refused before the bytearray is made
        (
            b"\x96" + (1 << 40).to_bytes(8, "little"),
            r"refused BYTEARRAY8 of 1099511627776 bytes: the file holds only 12",
        ),
    ],
    ids=["list-of-bytearray", "list", "set", "reconstruct", "ndarray", "bytearray8"],
)
def test_sizes_taken_from_the_file_are_charged_to_a_budget(tmp_path, opcodes, pattern):
    _refused(PROTO4 + opcodes + STOP, tmp_path, pattern)


def _array_state(dtype_opcodes: bytes, data: bytes, shape: int = 1) -> bytes:
    """An empty reconstructed array, then BUILD with (1, (shape,), <dtype>, False, data)."""
    empty = (
        _global("numpy.core.multiarray", "_reconstruct")
        + _global("numpy", "ndarray")
        + b"K\x00"
        + TUPLE1
        + b"C\x01b"
        + TUPLE3
        + REDUCE
    )
    state = b"(K\x01" + _int(shape) + TUPLE1 + dtype_opcodes + b"\x89C" + bytes([len(data)]) + data + b"t"
    return PROTO4 + empty + state + BUILD + STOP


def _dtype(code: bytes, state_flags: int | None = None) -> bytes:
    d = _global("numpy", "dtype") + b"\x8c" + bytes([len(code)]) + code + b"\x89\x88" + TUPLE3 + REDUCE
    if state_flags is not None:  # dtype state (3, '|', None, None, None, 8, 1, flags)
        d += b"(K\x03\x8c\x01|NNNK\x08K\x01K" + bytes([state_flags]) + b"t" + BUILD
    return d


@pytest.mark.parametrize(
    "data, pattern",
    [
        # an object array: its state's bytes would be read as PyObject pointers
        (_array_state(_dtype(b"O8"), b"A" * 8), r"refused numpy\.dtype with dtype object \(it holds Python objects\)"),
        # a void dtype whose state sets the "holds objects" flag: the same pointers, disguised
        (_array_state(_dtype(b"V8", state_flags=1), b"A" * 8), r"refused dtype \|V8 \(it holds Python objects\)"),
        # an array state declaring 2**40 float64 elements for 8 bytes of data
        (_array_state(_dtype(b"f8"), b"A" * 8, shape=1 << 40), r"refused numpy array of 8796093022208 bytes: .*"),
        # a numpy scalar given a state afterwards (numpy never pickles one so)
        (
            PROTO4
            + _global("numpy.core.multiarray", "scalar")
            + _dtype(b"f8")
            + b"C\x08"
            + b"\0" * 8
            + b"\x86"
            + REDUCE
            + b"K\x01"
            + BUILD
            + STOP,
            r"refused setting the state of a numpy float64 scalar",
        ),
    ],
    ids=["object-dtype", "object-flag", "shape", "scalar-state"],
)
def test_array_states_are_checked_before_numpy_sees_them(tmp_path, data, pattern):
    _refused(data, tmp_path, pattern)


def test_a_valid_array_state_written_by_hand_loads():
    x = safe_loads(_array_state(_dtype(b"f8"), np.arange(2.0).tobytes(), shape=2))
    np.testing.assert_array_equal(x, [0.0, 1.0])
    assert type(x) is np.ndarray


@pytest.mark.parametrize("protocol", [2, 3, 4, 5])
def test_large_ordinary_pickles_stay_within_the_budget(protocol):
    data = {
        "X": np.random.default_rng(0).normal(size=(2000, 300)),
        "b": bytearray(b"ab" * 1000),
        "s": {1, 2, 3},
        "f": frozenset({4}),
        "l": list(range(1000)),
        "t": tuple(range(10)),
    }
    raw = pickle.dumps(data, protocol=protocol)
    got = safe_loads(raw)
    np.testing.assert_array_equal(got["X"], data["X"])
    assert type(got["X"]) is np.ndarray and got["X"].flags.writeable
    assert (got["b"], got["s"], got["f"], got["l"], got["t"]) == (data["b"], data["s"], data["f"], data["l"], data["t"])


def test_the_workflow_plan_refuses_both_files_with_one_line(tmp_path):
    for data in (BYTEARRAY_1GIB, BINBYTES8_MAX):
        path = tmp_path / f"features-{len(data)}.bin"
        path.write_bytes(data)
        config = load_config({"dataset": {"source": "features", "path": str(path)}})
        with pytest.raises(pickle.UnpicklingError) as err:
            make_plan(config)
        assert str(err.value).startswith(f"{path}: ") and "\n" not in str(err.value)

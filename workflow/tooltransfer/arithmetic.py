"""The arithmetic a run computes in, and its record in every latent and result file.

Two modes (config ``arithmetic``):

* ``reproducible`` (default): the same bits on every x86-64 CPU with AVX2, Intel or AMD, with
  or without AVX-512/AMX, on any number of threads. TL trains in float32 on the CPU, and each
  numerical library runs the code path :data:`PINS` names (its AVX2 kernels) instead of the
  best one of the machine at hand; every job computes on one thread (:func:`job_threads`:
  torch's and OpenBLAS's multi-threaded kernels round differently for some shapes).
* ``fast``: every library picks its fastest kernels for the machine (bf16 TL on CPUs with
  AMX/AVX512-BF16 and on GPUs, CUDA when present): faster, and machine-dependent bits.

The pins are environment variables, read by each library when it loads: the Snakefile sets
them (:func:`environment`) before any job starts, so every job (local or on a cluster, whose
job re-reads the Snakefile) inherits them. A job checks them at its start (:func:`check_job`).

A file's record has two parts: ``arithmetic`` (what decides the bits: mode, device, precision,
Adam update, code path, the libraries' versions; equal on every machine under
``reproducible``) and ``machine`` (the CPU model, its best ISA level, the job's threads: what
differs from one machine to the next without changing a bit under ``reproducible``; threads:
those the job computed on).
"""

from __future__ import annotations

import os
import platform
import sys
from importlib import metadata
from pathlib import Path

from . import code

MODES = ("reproducible", "fast")
#: the environment variable that tells a job its mode (set by :func:`environment`)
MODE_VARIABLE = "TOOLTRANSFER_ARITHMETIC"
#: the code path of ``reproducible``: every x86-64 CPU since 2013-2015 has it
PINNED_ISA = "AVX2"
#: library -> code path, under ``reproducible`` (environment variable -> value)
PINS = {
    # torch's MKL (fp32 matmuls): its AVX2 branch, strict: the same bits on any thread count
    "MKL_CBWR": "AVX2,STRICT",
    # torch's own vectorized kernels (elementwise, reductions, Adam's fused step)
    "ATEN_CPU_CAPABILITY": "avx2",
    # torch's oneDNN (bf16 matmuls; unused by fp32 TL, pinned so that nothing escapes)
    "ONEDNN_MAX_CPU_ISA": "AVX2",
    # numpy's and scipy's OpenBLAS (KEMA, the encoders' transforms, features)
    "OPENBLAS_CORETYPE": "Haswell",
    # numpy's own SIMD loops (log, exp, power, ...: the features' dB scale, KEMA's kernels):
    # its AVX2 level (X86_V3) at most, the dispatch targets beyond it switched off
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    # numba's code generation (librosa's jitted helpers): for an AVX2 CPU, not the host's
    "NUMBA_CPU_NAME": "haswell",
}
#: numpy's run-time dispatch targets beyond the pinned AVX2 level (numpy 2.4's names)
NUMPY_BEYOND_AVX2 = ("X86_V4", "AVX512_ICL", "AVX512_SPR", "AVX512F", "AVX512_SKX", "AVX512_CLX", "AVX512_CNL")
#: CPU flags (as in /proc/cpuinfo) that the pinned code path needs
PINNED_FLAGS = ("avx2", "fma")
#: the libraries whose versions decide the arithmetic
LIBRARIES = ("torch", "numpy", "scipy", "scikit-learn", "librosa")
#: ISA levels, best first: (name, flags that all must be present)
ISA_LEVELS = (
    ("AMX", ("amx_bf16",)),
    ("AVX512-BF16", ("avx512_bf16",)),
    ("AVX512", ("avx512f", "avx512bw", "avx512vl")),
    ("AVX2", ("avx2", "fma")),
)


def check_mode(mode: str) -> str:
    """``mode`` if it is one of :data:`MODES` (else a one-line error naming config key ``arithmetic``)."""
    if mode not in MODES:
        raise ValueError(f"config arithmetic: {mode!r} is not one of {', '.join(MODES)}")
    return mode


#: the thread pools' sizes under ``reproducible`` for the code that no job limits itself
#: (figures, features): one thread, whatever the machine's cores
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def environment(mode: str) -> dict[str, str]:
    """The environment variables every job of a ``mode`` run gets: the mode, and the pins and
    one-thread pools under ``reproducible``."""
    check_mode(mode)
    return {MODE_VARIABLE: mode, **({**PINS, **ONE_THREAD} if mode == "reproducible" else {})}


def resolve_tl(mode: str, tl: dict) -> dict:
    """``tl`` with ``device``/``precision`` resolved for ``mode``: ``auto`` is the CPU in fp32 under
    ``reproducible``; anything else is refused there in one line naming the key."""
    check_mode(mode)
    if mode == "fast":
        return dict(tl)
    out = dict(tl)
    for key, only in (("device", "cpu"), ("precision", "fp32")):
        value = out.get(key, "auto")
        if value not in ("auto", only):
            raise ValueError(
                f"config tl.{key}: {value!r} is not reproducible across machines "
                f"(arithmetic: reproducible computes in {only} on the CPU); set arithmetic: fast to use it"
            )
        out[key] = only
    return out


def mode() -> str:
    """This process's mode: its job's (:data:`MODE_VARIABLE`), else ``fast`` (nothing pinned)."""
    value = os.environ.get(MODE_VARIABLE, "fast")
    return value if value in MODES else "fast"


def job_threads(threads: int) -> int:
    """The threads a job of ``threads`` threads computes on: 1 under ``reproducible`` (torch's
    multi-threaded kernels round differently for some shapes, e.g. a single encoder's training,
    and OpenBLAS's multi-threaded products do too), else ``threads``."""
    return 1 if mode() == "reproducible" else int(threads)


def cpu_flags(cpuinfo: str | Path = "/proc/cpuinfo") -> set[str]:
    """The CPU's flags (empty where the file is unreadable)."""
    try:
        text = Path(cpuinfo).read_text(errors="replace")
    except OSError:
        return set()
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "flags":
            return set(value.split())
    return set()


def cpu_model(cpuinfo: str | Path = "/proc/cpuinfo") -> str:
    """The CPU's model name (``platform.processor()`` where /proc/cpuinfo has none)."""
    try:
        for line in Path(cpuinfo).read_text(errors="replace").splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                return value.strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def isa_level(flags) -> str:
    """The best of :data:`ISA_LEVELS` that ``flags`` provide (``below AVX2`` if none)."""
    flags = set(flags)
    for name, needed in ISA_LEVELS:
        if all(f in flags for f in needed):
            return name
    return "below AVX2"


def numpy_dispatch() -> list[str]:
    """The SIMD targets numpy dispatches to in this process beyond the pinned AVX2 level."""
    import numpy as np

    features = np._core._multiarray_umath.__cpu_features__
    return [name for name in NUMPY_BEYOND_AVX2 if features.get(name)]


def check_job(environ=None, flags=None, dispatch=None) -> None:
    """Refuse, in one line, a ``reproducible`` job whose pins are missing or not in effect, or
    whose CPU lacks AVX2. ``dispatch``: numpy's targets beyond AVX2 (default: this process's)."""
    environ = os.environ if environ is None else environ
    if environ.get(MODE_VARIABLE) != "reproducible":
        return
    wrong = [f"{k}={environ.get(k)!r}" for k, v in PINS.items() if environ.get(k) != v]
    if wrong:
        raise RuntimeError(
            f"arithmetic reproducible: this job's environment has {', '.join(wrong)} instead of the pins "
            f"{', '.join(f'{k}={v}' for k, v in PINS.items())} (run it through the Snakefile, which sets them)"
        )
    dispatch = numpy_dispatch() if dispatch is None else list(dispatch)
    if dispatch:
        raise RuntimeError(
            f"arithmetic reproducible: numpy dispatches to {', '.join(dispatch)} in this job although "
            f"NPY_DISABLE_CPU_FEATURES is set (numpy was imported before the pins were set)"
        )
    flags = cpu_flags() if flags is None else set(flags)
    missing = [f for f in PINNED_FLAGS if f not in flags]
    if flags and missing:
        raise RuntimeError(
            f"arithmetic reproducible needs a CPU with {'/'.join(PINNED_FLAGS)}; this one "
            f"({cpu_model()}) lacks {', '.join(missing)}: set arithmetic: fast"
        )


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def code_path(device: str, precision: str) -> str:
    """The code path a job's matmuls take: the pinned ISA, else the machine's (``CUDA`` on a GPU)."""
    if device == "cuda":
        return "CUDA"
    if mode() == "reproducible":
        return PINNED_ISA
    level = isa_level(cpu_flags())
    if precision == "bf16":
        return level
    torch = sys.modules.get("torch")
    return torch.backends.cpu.get_cpu_capability() if torch is not None else level


def record(*, device: str = "cpu", precision: str = "fp32", update: str | None = None, threads: int = 1) -> dict:
    """The ``arithmetic``, ``machine`` and ``code`` (:mod:`tooltransfer.code`) entries of a file
    a job writes (see the module doc)."""
    arith = {
        "mode": mode(),
        "device": str(device),
        "precision": str(precision),
        "update": update,
        "code_path": code_path(str(device), str(precision)),
        "libraries": {name: _version(name) for name in LIBRARIES},
    }
    if arith["mode"] == "reproducible":
        arith["pins"] = dict(PINS)
    machine = {"cpu": cpu_model(), "isa": isa_level(cpu_flags()), "threads": job_threads(threads)}
    return {"arithmetic": arith, "machine": machine, "code": code.recorded()}


def check_made_in_this_arithmetic(meta: dict, where) -> None:
    """Refuse, in one line, an input file (features) that records another arithmetic than this
    job's mode (under ``reproducible``: other pins too); a file that records none passes."""
    made = (meta or {}).get("arithmetic")
    if not made:
        return
    now = mode()
    if made.get("mode") != now or (now == "reproducible" and made.get("pins") != PINS):
        raise ValueError(
            f"{where}: made in arithmetic {label(made)}, but this job computes in {now}: "
            f"rerun what made it in this arithmetic (snakemake --forcerun featurize import_features)"
        )


def label(arith: dict) -> str:
    """One phrase naming an ``arithmetic`` entry, e.g. ``reproducible (fp32, AVX2)`` / ``fast (bf16, AMX)``."""
    return f"{arith.get('mode', '?')} ({arith.get('precision', '?')}, {arith.get('code_path', '?')})"


def common(entries) -> dict:
    """The one ``arithmetic`` entry that every ``(file, arithmetic entry)`` of ``entries`` has.

    A file without one, or two files of different arithmetics, is refused in one line naming them.
    """
    first = None
    for where, arith in entries:
        if not isinstance(arith, dict):
            raise ValueError(f"{where}: no 'arithmetic' entry (made before the arithmetic was recorded: rerun it)")
        if first is None:
            first = (where, arith)
        elif arith != first[1]:
            raise ValueError(
                f"{where} was computed in arithmetic {label(arith)} {_difference(first[1], arith)}, "
                f"{first[0]} in {label(first[1])}: one table cannot mix them (rerun one of them)"
            )
    if first is None:
        raise ValueError("no result files to take the arithmetic from")
    return first[1]


def _difference(a: dict, b: dict) -> str:
    keys = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    return f"(differs in {', '.join(keys)})" if keys else ""

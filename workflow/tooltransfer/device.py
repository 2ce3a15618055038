"""Where and in which precision the stacked models train: device and dtype selection."""

from __future__ import annotations

from pathlib import Path

import torch

DEVICES = ("auto", "cpu", "cuda")
PRECISIONS = ("auto", "fp32", "bf16")
#: CPU flags (as in /proc/cpuinfo) of hardware bf16 matrix arithmetic
BF16_CPU_FLAGS = ("amx_bf16", "avx512_bf16")


def resolve_device(preference: str, cuda_available: bool) -> str:
    """Device type for ``preference`` ("auto" | "cpu" | "cuda") given whether CUDA is usable."""
    if preference not in DEVICES:
        raise ValueError(f"device: {preference!r} is not one of {', '.join(DEVICES)}")
    if preference == "auto":
        return "cuda" if cuda_available else "cpu"
    if preference == "cuda" and not cuda_available:
        raise RuntimeError(
            "device: 'cuda' requested but torch sees no CUDA device "
            f"(torch {torch.__version__}); use device 'auto' or 'cpu'"
        )
    return preference


def select_device(preference: str = "auto") -> torch.device:
    """The torch device for ``preference``: "auto" = CUDA when available, else CPU."""
    return torch.device(resolve_device(preference, torch.cuda.is_available()))


def cpu_has_bf16(cpuinfo: str | Path = "/proc/cpuinfo") -> bool:
    """Whether the CPU advertises AMX-BF16 or AVX512-BF16 (False where the file is unreadable)."""
    from .arithmetic import cpu_flags

    return any(f in cpu_flags(cpuinfo) for f in BF16_CPU_FLAGS)


def resolve_precision(preference: str, device_type: str, bf16_supported: bool) -> torch.dtype:
    """Compute dtype for ``preference`` ("auto" | "fp32" | "bf16") on ``device_type``.

    "auto" is bf16 where the device has fast bf16 arithmetic (``bf16_supported``), else fp32.
    """
    if preference not in PRECISIONS:
        raise ValueError(f"precision: {preference!r} is not one of {', '.join(PRECISIONS)}")
    if device_type not in ("cpu", "cuda"):
        raise ValueError(f"device: {device_type!r} is neither 'cpu' nor 'cuda'")
    if preference == "fp32":
        return torch.float32
    if preference == "bf16":
        return torch.bfloat16
    return torch.bfloat16 if bf16_supported else torch.float32


def device_bf16_supported(device: torch.device) -> bool:
    """Fast bf16 on ``device``: CUDA's own report, or the CPU flags plus oneDNN."""
    device = torch.device(device)
    if device.type == "cuda":
        return bool(torch.cuda.is_bf16_supported())
    return cpu_has_bf16() and torch.backends.mkldnn.is_available()


def select_precision(preference: str = "auto", device: torch.device | str = "cpu") -> torch.dtype:
    """The compute dtype for ``preference`` on ``device`` (see :func:`resolve_precision`)."""
    device = torch.device(device)
    supported = device_bf16_supported(device) if preference == "auto" else False
    return resolve_precision(preference, device.type, supported)

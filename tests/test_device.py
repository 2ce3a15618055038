import pytest
import torch

from tooltransfer.device import cpu_has_bf16, resolve_device, resolve_precision, select_device, select_precision


def test_resolve_device_auto_prefers_cuda():
    assert resolve_device("auto", cuda_available=True) == "cuda"
    assert resolve_device("auto", cuda_available=False) == "cpu"
    assert resolve_device("cpu", cuda_available=True) == "cpu"
    assert resolve_device("cuda", cuda_available=True) == "cuda"


def test_forced_cuda_without_cuda_is_a_clear_error():
    with pytest.raises(RuntimeError, match="cuda"):
        resolve_device("cuda", cuda_available=False)
    if not torch.cuda.is_available():
        with pytest.raises(RuntimeError, match="cuda"):
            select_device("cuda")


def test_unknown_device_or_precision():
    with pytest.raises(ValueError, match="device"):
        resolve_device("tpu", cuda_available=False)
    with pytest.raises(ValueError, match="precision"):
        resolve_precision("fp16", "cpu", True)


def test_select_device_on_this_machine():
    assert select_device("cpu") == torch.device("cpu")
    assert select_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")


def test_resolve_precision():
    for device in ("cpu", "cuda"):
        assert resolve_precision("auto", device, bf16_supported=True) == torch.bfloat16
        assert resolve_precision("auto", device, bf16_supported=False) == torch.float32
        assert resolve_precision("fp32", device, bf16_supported=True) == torch.float32
        assert resolve_precision("bf16", device, bf16_supported=False) == torch.bfloat16


def test_select_precision_on_this_cpu():
    assert select_precision("fp32", "cpu") == torch.float32
    assert select_precision("bf16", "cpu") == torch.bfloat16
    expected = torch.bfloat16 if cpu_has_bf16() and torch.backends.mkldnn.is_available() else torch.float32
    assert select_precision("auto", "cpu") == expected


def test_cpu_has_bf16_reads_the_flags(tmp_path):
    f = tmp_path / "cpuinfo"
    f.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx512f avx512_bf16 amx_tile\n\nprocessor\t: 1\n")
    assert cpu_has_bf16(f)
    f.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx2 avx512f\n")
    assert not cpu_has_bf16(f)
    f.write_text("flags : amx_bf16\n")
    assert cpu_has_bf16(f)
    # a flag name only counts as a whole word, and only on the flags line
    f.write_text("model name : avx512_bf16 emulator\nflags : fpu avx512_bf16x\n")
    assert not cpu_has_bf16(f)
    assert not cpu_has_bf16(tmp_path / "missing")

"""Which arithmetic the LIDAR trunk uses: ``model.precision=auto`` picks bf16 where the hardware
runs it natively (x86 CPUs with AVX512-BF16 or AMX, CUDA GPUs with bf16) and fp32 elsewhere,
where emulated bf16 is slower than fp32."""

from __future__ import annotations

import functools
from pathlib import Path

import torch

# /proc/cpuinfo flags of native bf16 matrix arithmetic on x86 (oneDNN uses either).
CPU_BF16_FLAGS = ("avx512_bf16", "amx_bf16")


@functools.cache
def cpu_has_native_bf16(cpuinfo: str = "/proc/cpuinfo") -> bool:
    """Whether this CPU has AVX512-BF16 or AMX-BF16 (False where /proc/cpuinfo is unreadable)."""
    try:
        flags = set(
            " ".join(
                line for line in Path(cpuinfo).read_text().splitlines() if line.startswith("flags")
            ).split()
        )
    except OSError:
        return False
    return any(flag in flags for flag in CPU_BF16_FLAGS)


def native_bf16(device: torch.device) -> bool:
    """Whether ``device`` computes bf16 natively (CUDA: ``torch.cuda.is_bf16_supported``)."""
    if device.type == "cuda":
        return torch.cuda.is_bf16_supported()
    if device.type == "cpu":
        return cpu_has_native_bf16()
    return False


def use_bf16(precision: str, device: torch.device) -> bool:
    """``precision`` ("fp32", "bf16", "auto") on ``device`` -> whether to autocast to bf16."""
    return precision == "bf16" or (precision == "auto" and native_bf16(device))

"""Which hardware a figure came from: training times and benchmark rates are only comparable on
the same CPU.

``experiment=robust_long`` took 65-69 min on the 2 vCPUs of one development VM and ~2.5-3 h on
those of another (AMD EPYC, Zen 1, AVX2 only: its PPO update 10.5-14 s an iteration instead of
3.9 s; float32 matrix products at 24 / 37 GFLOP/s on 1 / 2 threads), so run summaries and benchmark
JSON record these facts. Imports nothing of navrl.
"""

from __future__ import annotations

import functools
import os
import platform
from pathlib import Path
from typing import Any

import torch

# /proc/cpuinfo flags of native bf16 matrix arithmetic on x86 (oneDNN uses either).
CPU_BF16_FLAGS = ("avx512_bf16", "amx_bf16")


def _cpuinfo_lines(cpuinfo: str) -> list[str]:
    """The lines of ``cpuinfo`` (``/proc/cpuinfo``); none where it is unreadable (macOS, Windows)."""
    try:
        return Path(cpuinfo).read_text().splitlines()
    except OSError:
        return []


@functools.cache
def cpu_has_native_bf16(cpuinfo: str = "/proc/cpuinfo") -> bool:
    """Whether this CPU has AVX512-BF16 or AMX-BF16 (False where /proc/cpuinfo is unreadable)."""
    flags = " ".join(line for line in _cpuinfo_lines(cpuinfo) if line.startswith("flags")).split()
    return any(flag in flags for flag in CPU_BF16_FLAGS)


def cpu_model(cpuinfo: str = "/proc/cpuinfo") -> str:
    """The CPU's model name (``/proc/cpuinfo``'s first "model name"; ``platform.processor()``
    where that file is missing, as on macOS and Windows; "unknown" if both are empty)."""
    for line in _cpuinfo_lines(cpuinfo):
        key, _, value = line.partition(":")
        if key.strip() == "model name" and value.strip():
            return value.strip()
    return platform.processor() or "unknown"


def machine_facts(cpuinfo: str = "/proc/cpuinfo") -> dict[str, Any]:
    """What decides this process's speed: CPU model, the vector ISA torch dispatches to (AVX2,
    AVX512, ...), native bf16, usable cores, torch threads, torch version and architecture."""
    return {
        "cpu": cpu_model(cpuinfo),
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "native_bf16": cpu_has_native_bf16(cpuinfo),
        "cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "torch": torch.__version__,
        "arch": platform.machine(),
    }


def describe_machine(facts: dict[str, Any] | None = None) -> str:
    """One line for a summary: "AMD EPYC (AVX2, no native bf16), 2 cores, 2 torch threads"."""
    f = facts if facts is not None else machine_facts()
    bf16 = "native bf16" if f["native_bf16"] else "no native bf16"
    threads = f"{f['cores']} cores, {f['torch_threads']} torch threads"
    return f"{f['cpu']} ({f['cpu_capability']}, {bf16}), {threads}"

"""Which arithmetic the LIDAR trunk uses: ``model.precision=auto`` picks bf16 where the hardware
runs it natively (x86 CPUs with AVX512-BF16 or AMX, CUDA GPUs with bf16) and fp32 elsewhere,
where emulated bf16 is slower than fp32."""

from __future__ import annotations

import copy

import torch
from torch import nn

# Called through this module's global, so a test can patch what the models see.
from navrl.machine import cpu_has_native_bf16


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


def fp32_copy(module: nn.Module) -> nn.Module:
    """A deep copy of ``module`` whose LIDAR trunks (every submodule with a ``precision``) run
    fp32 on any device: what a file for another machine must compute (ONNX runtimes refuse a bf16
    conv, and the robot's CPU may lack bf16)."""
    module = copy.deepcopy(module)
    for sub in module.modules():
        if isinstance(getattr(sub, "precision", None), str):
            sub.precision = "fp32"
    return module

"""Policy runners for the robot: PyTorch eager, TorchScript or onnxruntime, one call signature.

Each runner maps ``(lidar [B, F, R] m, goal_polar [B, 2], velocity [B, 2])`` float32 tensors to the
deterministic action ``[B, 2]`` (v m/s, omega rad/s) as a float32 tensor, without autograd.

Example:
    >>> policy = load_runner("exported/navigator.onnx")
    >>> action = policy(lidar, goal_polar, velocity)
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Protocol

import torch
from torch import Tensor, nn

INPUT_NAMES = ("lidar", "goal_polar", "velocity")
ORT_INSTALL = "pip install onnxruntime (or pip install -e '.[deploy]')"


class PolicyRunner(Protocol):
    """(lidar [B, F, R] m, goal_polar [B, 2], velocity [B, 2]) -> action [B, 2] (m/s, rad/s)."""

    def __call__(self, lidar: Tensor, goal_polar: Tensor, velocity: Tensor) -> Tensor: ...


class TorchRunner:
    """Runs an ``nn.Module`` (eager or TorchScript) under ``torch.inference_mode``."""

    def __init__(self, module: nn.Module) -> None:
        self.module = module.eval()

    def __call__(self, lidar: Tensor, goal_polar: Tensor, velocity: Tensor) -> Tensor:
        with torch.inference_mode():
            return self.module(lidar, goal_polar, velocity)


def load_torchscript(path: str | Path) -> nn.Module:
    """Loads a TorchScript file on the CPU (torch 2.13 marks ``torch.jit`` deprecated; it still works).

    TorchScript's unpickler resolves only TorchScript types: a file naming any other global (a
    crafted pickle) is refused with ValueError, never run."""
    if not Path(path).is_file():
        raise ValueError(f"policy file {str(path)!r} does not exist")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            return torch.jit.load(str(path), map_location="cpu")
        except RuntimeError as err:
            detail = next((line.strip() for line in str(err).splitlines() if line.strip()), "unreadable")
            raise ValueError(f"{str(path)!r} is not a TorchScript policy navrl can load: {detail}") from err


class OnnxRunner:
    """Runs an ONNX file with onnxruntime's CPU provider on ``threads`` intra-op threads."""

    def __init__(self, path: str | Path, threads: int = 1) -> None:
        try:
            import onnxruntime as ort
        except ImportError as err:
            raise ImportError(f"running an ONNX policy needs onnxruntime: {ORT_INSTALL}") from err
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        self.session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])

    def __call__(self, lidar: Tensor, goal_polar: Tensor, velocity: Tensor) -> Tensor:
        feed = {k: v.detach().cpu().numpy() for k, v in zip(INPUT_NAMES, (lidar, goal_polar, velocity))}
        return torch.from_numpy(self.session.run(None, feed)[0])


def load_runner(path: str | Path, threads: int = 1) -> PolicyRunner:
    """A runner for an exported ``*.onnx`` or TorchScript ``*.ts.pt`` file (by suffix)."""
    path = Path(path)
    if path.suffix == ".onnx":
        return OnnxRunner(path, threads)
    if path.suffix == ".pt":
        return TorchRunner(load_torchscript(path))
    raise ValueError(f"{str(path)!r}: expected an exported .onnx or .ts.pt file")

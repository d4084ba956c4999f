"""Export a navigator policy to TorchScript and ONNX, with a JSON metadata file beside them.

Files written into ``out_dir`` (``stem`` defaults to ``navigator``)::

    <stem>.ts.pt   TorchScript (traced) DeterministicNavigator
    <stem>.onnx    ONNX, dynamic batch dim, inputs lidar/goal_polar/velocity, output action
    <stem>.json    PolicyMeta: beams, frames, LIDAR range, action box, dt, config name

Example:
    >>> paths = export_checkpoint("outputs/run/policy.pt", "exported")
    >>> sorted(paths)
    ['metadata', 'onnx', 'torchscript']
"""

from __future__ import annotations

import warnings
from pathlib import Path

import torch
from torch import Tensor, nn

from navrl.config.schema import GameConfig
from navrl.deploy.policy import DeterministicNavigator, PolicyMeta
from navrl.deploy.runtime import INPUT_NAMES
from navrl.models.precision import fp32_copy
from navrl.training.checkpoint import CheckpointError
from navrl.training.pretrained import load_policy

OUTPUT_NAMES = ("action",)
# Opset of the ONNX file; 17 is read by onnxruntime >= 1.12, which covers the robots' ARM wheels.
ONNX_OPSET = 17


def meta_from_game(game: GameConfig, config_name: str = "", source: str = "") -> PolicyMeta:
    """PolicyMeta of a navigator trained on ``game`` (LIDAR layout, action box, dt)."""
    env = game.env
    lim = env.limits
    return PolicyMeta(
        n_beams=env.lidar.n_beams,
        n_frames=env.lidar.n_frames,
        max_range=env.lidar.max_range,
        action_low=(lim.navigator_v_min, -lim.navigator_omega_max),
        action_high=(lim.navigator_v_max, lim.navigator_omega_max),
        dt=env.dt,
        config_name=config_name,
        source=source,
    )


def example_inputs(meta: PolicyMeta, batch: int = 1, generator: torch.Generator | None = None) -> tuple:
    """Random (lidar [B, F, R] in [0, max_range] m, goal_polar [B, 2], velocity [B, 2]) in the box."""
    g = generator
    lidar = torch.rand(batch, meta.n_frames, meta.n_beams, generator=g) * meta.max_range
    dist = torch.rand(batch, 1, generator=g) * 2 * meta.max_range
    bearing = (torch.rand(batch, 1, generator=g) * 2 - 1) * torch.pi
    low, high = torch.tensor(meta.action_low), torch.tensor(meta.action_high)
    velocity = low + (high - low) * torch.rand(batch, 2, generator=g)
    return lidar, torch.cat((dist, bearing), dim=-1), velocity


def export_torchscript(module: nn.Module, inputs: tuple[Tensor, ...], path: str | Path) -> Path:
    """Traces ``module`` on ``inputs`` (batch dim stays dynamic) and saves it to ``path``."""
    path = Path(path)
    with torch.no_grad(), warnings.catch_warnings():
        # The encoder's input-shape check turns into a constant: fine, shapes are fixed but the batch.
        # torch 2.13 marks torch.jit deprecated; TorchScript still loads from C++ (libtorch) and Python.
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        warnings.simplefilter("ignore", DeprecationWarning)
        traced = torch.jit.freeze(torch.jit.trace(module.eval(), inputs, check_trace=False))
    traced.save(str(path))
    return path


def export_onnx(module: nn.Module, inputs: tuple[Tensor, ...], path: str | Path) -> Path:
    """Writes ``module`` as ONNX with a dynamic batch dim ``B`` on every input and the output."""
    path = Path(path)
    axes = {name: {0: "B"} for name in (*INPUT_NAMES, *OUTPUT_NAMES)}
    with torch.no_grad(), warnings.catch_warnings():
        # torch 2.13 prefers the torch.export-based exporter; the TorchScript-based one needs only
        # `onnx`, handles this conv/linear net exactly and exports in ~1 s.
        warnings.simplefilter("ignore", DeprecationWarning)
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        torch.onnx.export(
            module.eval(),
            inputs,
            str(path),
            input_names=list(INPUT_NAMES),
            output_names=list(OUTPUT_NAMES),
            dynamic_axes=axes,
            opset_version=ONNX_OPSET,
            dynamo=False,
        )
    return path


def export_navigator(
    actor: nn.Module, meta: PolicyMeta, out_dir: str | Path, stem: str = "navigator"
) -> dict[str, Path]:
    """Writes a navigator ProbabilisticActor as TorchScript + ONNX + metadata; returns their paths by kind."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # fp32 whatever the run trained in (model.precision=auto is bf16 on a CPU that has it).
    module = fp32_copy(DeterministicNavigator.from_actor(actor)).eval()
    inputs = example_inputs(meta, batch=2, generator=torch.Generator().manual_seed(0))
    return {
        "torchscript": export_torchscript(module, inputs, out / f"{stem}.ts.pt"),
        "onnx": export_onnx(module, inputs, out / f"{stem}.onnx"),
        "metadata": meta.to_json(out / f"{stem}.json"),
    }


def export_checkpoint(
    name_or_path: str | Path, out_dir: str | Path, stem: str = "navigator"
) -> dict[str, Path]:
    """Exports the navigator of a shipped name, a ``policy.pt`` or a run's ``checkpoints/last.pt``."""
    actors, cfg = load_policy(name_or_path)
    if cfg.model.privileged_actor:
        raise CheckpointError(
            f"{str(name_or_path)!r} was trained with model.privileged_actor=true: its actor reads the"
            " simulator's exact state, so it is a ceiling row for evaluation and cannot be exported"
        )
    meta = meta_from_game(cfg.game(), config_name=cfg.name, source=str(name_or_path))
    return export_navigator(actors["navigator_actor"], meta, out_dir, stem)

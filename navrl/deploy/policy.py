"""The navigator's deterministic policy as a plain ``nn.Module`` (tensors in, action out), for export.

``DeterministicNavigator(lidar [B, F, R] m, goal_polar [B, 2] (m, rad), velocity [B, 2] (m/s, rad/s))
-> action [B, 2] (v m/s, omega rad/s)``: the TanhNormal's deterministic sample, i.e. what the
TensorDict actor returns under ``set_exploration_type(ExplorationType.DETERMINISTIC)``:
``low + (high - low) * (tanh(loc) + 1) / 2`` per action dim (the scale is ignored).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from torch import Tensor, nn

from navrl.models.navigator import NavigatorActorNet, PrivilegedActorNet

METADATA_FORMAT = "navrl-deploy-policy-v1"


@dataclass(frozen=True)
class PolicyMeta:
    """What a robot-side runtime needs besides the weights (SI units; written beside exports as JSON)."""

    n_beams: int
    n_frames: int
    max_range: float
    action_low: tuple[float, float]
    action_high: tuple[float, float]
    dt: float
    config_name: str = ""
    source: str = ""

    def to_json(self, path: str | Path) -> Path:
        """Writes the metadata (plus the input/output layout) to ``path``; returns it."""
        path = Path(path)
        data = {"format": METADATA_FORMAT, **asdict(self)}
        data["inputs"] = {
            "lidar": ["B", self.n_frames, self.n_beams],
            "goal_polar": ["B", 2],
            "velocity": ["B", 2],
        }
        data["outputs"] = {"action": ["B", 2]}
        data["units"] = {
            "lidar": "m, clipped to max_range, beam 0 ahead, counter-clockwise, oldest frame first",
            "goal_polar": "(distance m, bearing rad in (-pi, pi])",
            "velocity": "(v m/s, omega rad/s)",
            "action": "(v m/s, omega rad/s) in [action_low, action_high]",
        }
        path.write_text(json.dumps(data, indent=2) + "\n")
        return path

    @classmethod
    def from_json(cls, path: str | Path) -> PolicyMeta:
        """Reads a file written by :meth:`to_json` (raises ValueError on another format)."""
        data = json.loads(Path(path).read_text())
        if data.get("format") != METADATA_FORMAT:
            raise ValueError(f"{str(path)!r} is not a {METADATA_FORMAT} metadata file")
        return cls(
            n_beams=int(data["n_beams"]),
            n_frames=int(data["n_frames"]),
            max_range=float(data["max_range"]),
            action_low=tuple(float(x) for x in data["action_low"]),
            action_high=tuple(float(x) for x in data["action_high"]),
            dt=float(data["dt"]),
            config_name=str(data.get("config_name", "")),
            source=str(data.get("source", "")),
        )


class DeterministicNavigator(nn.Module):
    """(lidar [B, F, R] m, goal_polar [B, 2], velocity [B, 2]) -> deterministic action [B, 2] in the box."""

    def __init__(self, net: NavigatorActorNet, low: Tensor, high: Tensor) -> None:
        super().__init__()
        self.net = net
        self.register_buffer("centre", ((high + low) / 2).detach().clone())
        self.register_buffer("half_width", ((high - low) / 2).detach().clone())

    @classmethod
    def from_actor(cls, actor: nn.Module) -> DeterministicNavigator:
        """Wraps the net and action box of a navigator ``ProbabilisticActor`` (from navrl.models.builders)."""
        net = actor[0].module
        if not isinstance(net, NavigatorActorNet):
            raise TypeError(f"expected a navigator actor built by navrl.models.builders, got {type(net)}")
        if isinstance(net, PrivilegedActorNet):
            raise TypeError(
                "this navigator actor reads the simulator's exact state (model.privileged_actor=true):"
                " a ceiling row for evaluation, not a policy a robot can run"
            )
        kwargs = actor[-1].distribution_kwargs
        return cls(net, kwargs["low"], kwargs["high"])

    def forward(self, lidar: Tensor, goal_polar: Tensor, velocity: Tensor) -> Tensor:
        loc, _ = self.net(lidar, goal_polar, velocity)
        return self.centre + self.half_width * torch.tanh(loc)

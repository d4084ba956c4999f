"""The navigator's networks: the paper's Fig. 2 conv LIDAR trunk, an actor and a critic on it.

Shapes: ``*B`` is any number of leading batch dims (``[E]``, ``[E, K]``, ``[E, T, K]``, ...), F the
LIDAR frames (oldest first), R the beams. Scans are in metres; the trunk scales them as the
authors do (``r / max_range - 0.5``, so readings lie in [-0.5, 0.5]).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from navrl.config.model_schema import ModelConfig, validate_model
from navrl.models.heads import GaussianHead, ValueHead
from navrl.models.precision import use_bf16


def normalise_scan(scan: Tensor, max_range: float) -> Tensor:
    """scan [*B, F, R] in m -> scan / max_range - 0.5 (0 m -> -0.5, max_range -> 0.5)."""
    return scan / max_range - 0.5


def conv_out_len(length: int, kernel: int, stride: int, padding: int) -> int:
    """Output length of a Conv1d (dilation 1) on an input of ``length`` samples."""
    return (length + 2 * padding - kernel) // stride + 1


def fig2_conv_lengths(length: int, cfg: ModelConfig, what: str, hint: str) -> int:
    """Sequence length after Fig. 2's two convs on ``length`` samples; a clear error if none is left."""
    l1 = conv_out_len(length, cfg.conv1_kernel, cfg.conv1_stride, cfg.conv1_padding)
    l2 = conv_out_len(l1, cfg.conv2_kernel, cfg.conv2_stride, cfg.conv2_padding)
    if l1 < 1 or l2 < 1:
        raise ValueError(f"{what} are too few for the conv trunk (lengths {length} -> {l1} -> {l2}): {hint}")
    return l2


class ChannelsLastConv1d(nn.Conv1d):
    """An ``nn.Conv1d`` (same parameters, state dict and result up to float rounding) computed on
    CPU as a unit-height conv2d in channels-last layout: [B, C_in, L] -> [B, C_out, L_out].

    oneDNN's NHWC kernels are faster than its Conv1d path for these few-channel convs (fwd + bwd
    of the Fig. 2 trunk at batch 1024 on 2 cores: 99 vs 120 ms median). The output is a channels-last
    view; elementwise ops keep that layout, the next conv reads it without a copy.
    """

    def forward(self, x: Tensor) -> Tensor:
        if x.device.type != "cpu" or self.padding_mode != "zeros" or isinstance(self.padding, str):
            return super().forward(x)
        x4 = x.unsqueeze(-2).contiguous(memory_format=torch.channels_last)
        w4 = self.weight.unsqueeze(-2).contiguous(memory_format=torch.channels_last)
        stride, padding, dilation = self.stride[0], self.padding[0], self.dilation[0]
        y = F.conv2d(x4, w4, self.bias, (1, stride), (0, padding), (1, dilation), self.groups)
        return y.squeeze(-2)


def fig2_convs(in_channels: int, cfg: ModelConfig) -> list[nn.Module]:
    """Fig. 2's conv pair: Conv1d(in->C) -> ReLU -> Conv1d(C->C) -> ReLU -> Flatten (``model.conv*``)."""
    c = cfg.conv_channels
    conv = ChannelsLastConv1d if cfg.conv_channels_last else nn.Conv1d
    return [
        conv(in_channels, c, cfg.conv1_kernel, cfg.conv1_stride, cfg.conv1_padding),
        nn.ReLU(),
        conv(c, c, cfg.conv2_kernel, cfg.conv2_stride, cfg.conv2_padding),
        nn.ReLU(),
        nn.Flatten(),
    ]


def lidar_features(n_beams: int, cfg: ModelConfig) -> int:
    """Number of features after the two convs and the flatten (2880 for 360 beams, 32 channels)."""
    hint = "lower model.conv1_kernel/conv2_kernel or the strides"
    return cfg.conv_channels * fig2_conv_lengths(n_beams, cfg, f"{n_beams} LIDAR beams", hint)


class LidarEncoder(nn.Module):
    """(lidar [*B, F, R] m, goal_polar [*B, 2] (m, rad), velocity [*B, 2] (m/s, rad/s)) -> [*B, hidden]."""

    def __init__(
        self,
        n_frames: int,
        n_beams: int,
        max_range: float,
        extra_dim: int = 4,
        cfg: ModelConfig | None = None,
    ) -> None:
        super().__init__()
        cfg = validate_model(cfg if cfg is not None else ModelConfig())
        if not max_range > 0:
            raise ValueError(f"max_range must be > 0 m, got {max_range}")
        self.n_frames, self.n_beams, self.max_range = int(n_frames), int(n_beams), float(max_range)
        self.out_features = cfg.hidden
        self.flat_features = lidar_features(n_beams, cfg)
        self.conv = nn.Sequential(
            *fig2_convs(n_frames, cfg), nn.Linear(self.flat_features, cfg.lidar_fc), nn.ReLU()
        )
        self.fc = nn.Sequential(nn.Linear(cfg.lidar_fc + extra_dim, cfg.hidden), nn.ReLU())
        self.precision = cfg.precision

    def forward(self, lidar: Tensor, goal_polar: Tensor, velocity: Tensor) -> Tensor:
        f, r = self.n_frames, self.n_beams
        if lidar.shape[-2:] != (f, r):
            raise ValueError(f"lidar must be [*B, {f}, {r}], got {list(lidar.shape)}")
        batch = lidar.shape[:-2]
        scan = normalise_scan(lidar.reshape(-1, f, r), self.max_range)
        if use_bf16(self.precision, lidar.device):
            with torch.autocast(lidar.device.type, dtype=torch.bfloat16):
                return self._trunk(scan, goal_polar, velocity, batch).float()
        return self._trunk(scan, goal_polar, velocity, batch)

    def _trunk(self, scan: Tensor, goal_polar: Tensor, velocity: Tensor, batch: torch.Size) -> Tensor:
        z = self.conv(scan).reshape(*batch, -1)
        return self.fc(torch.cat((z, goal_polar, velocity), dim=-1))


class _EncodedHead(nn.Module):
    """A LIDAR encoder of its own followed by ``head``; the actor and the critic differ only there."""

    def __init__(
        self, n_frames: int, n_beams: int, max_range: float, extra_dim: int, cfg: ModelConfig | None
    ) -> None:
        super().__init__()
        self.cfg = validate_model(cfg if cfg is not None else ModelConfig())
        self.encoder = LidarEncoder(n_frames, n_beams, max_range, extra_dim, self.cfg)

    def forward(self, lidar: Tensor, goal_polar: Tensor, velocity: Tensor):
        return self.head(self.encoder(lidar, goal_polar, velocity))


class NavigatorActorNet(_EncodedHead):
    """(lidar [*B, F, R] m, goal_polar [*B, 2], velocity [*B, 2]) -> pre-tanh (loc, scale), each [*B, D]."""

    def __init__(
        self,
        n_frames: int,
        n_beams: int,
        max_range: float,
        action_dim: int = 2,
        extra_dim: int = 4,
        cfg: ModelConfig | None = None,
    ) -> None:
        super().__init__(n_frames, n_beams, max_range, extra_dim, cfg)
        self.head = GaussianHead(self.cfg.hidden, action_dim, self.cfg.init_log_std)


class NavigatorCriticNet(_EncodedHead):
    """(lidar [*B, F, R] m, goal_polar [*B, 2], velocity [*B, 2]) -> state value [*B, 1]; own encoder."""

    def __init__(
        self,
        n_frames: int,
        n_beams: int,
        max_range: float,
        extra_dim: int = 4,
        cfg: ModelConfig | None = None,
    ) -> None:
        super().__init__(n_frames, n_beams, max_range, extra_dim, cfg)
        self.head = ValueHead(self.cfg.hidden)


def relative_agents(
    pose: Tensor, velocity: Tensor, active: Tensor, n_navigators: int
) -> tuple[Tensor, Tensor]:
    """Every agent seen from each navigator: features ``[*B, K, N, 4]`` and presence ``[*B, K, N]``.

    pose ``[*B, N, 3]``, velocity ``[*B, N, 2]`` (v, omega), active ``[*B, N]``; the first K agents
    are the navigators. Features: agent j's position (m) and velocity (m/s) relative to navigator k,
    in k's frame. Presence is False for k itself and for agents out of the world (features zeroed).
    """
    k = n_navigators
    heading = pose[..., :k, 2:3]  # [*B, K, 1]
    cos, sin = heading.cos(), heading.sin()
    d = pose[..., None, :, :2] - pose[..., :k, None, :2]  # [*B, K, N, 2]
    speed = velocity[..., 0]
    vxy = torch.stack((speed * pose[..., 2].cos(), speed * pose[..., 2].sin()), -1)  # [*B, N, 2]
    rel_v = vxy[..., None, :, :] - vxy[..., :k, None, :]

    def local(v: Tensor) -> Tensor:
        return torch.stack((cos * v[..., 0] + sin * v[..., 1], -sin * v[..., 0] + cos * v[..., 1]), -1)

    n = pose.shape[-2]
    others = torch.arange(n, device=pose.device)[None, :] != torch.arange(k, device=pose.device)[:, None]
    present = active[..., None, :] & others  # [*B, K, N]
    features = torch.cat((local(d), local(rel_v)), -1) * present[..., None].to(pose.dtype)
    return features, present


def privileged_features(pose: Tensor, velocity: Tensor, active: Tensor, tau: Tensor, paradigm: Tensor,
                        opponent: Tensor, n_paradigms: int, n_opponents: int) -> Tensor:  # fmt: skip
    """What the protagonist's critic may know and its LIDAR does not: ``[*B, M * 5 + 1 + P + O]``.

    pose ``[*B, N, 3]``, velocity ``[*B, N, 2]`` (v, omega), active ``[*B, N]``, tau / paradigm /
    opponent ``[*B, 1]``; agent 0 is the protagonist. Per adversary (agent order): position (m)
    and velocity (m/s) relative to the protagonist in its frame, and 1 if it is in the world (all
    zeros once removed); then tau and one-hot paradigm and opponent codes.
    """
    seen, present = relative_agents(pose, velocity, active, 1)
    here = present[..., 0, 1:, None].to(pose.dtype)  # the adversaries, seen from the protagonist
    per_adv = torch.cat((seen[..., 0, 1:, :], here), -1)
    one_hot = torch.nn.functional.one_hot
    return torch.cat(
        (
            per_adv.flatten(-2),
            tau.to(pose.dtype),
            one_hot(paradigm.squeeze(-1).long(), n_paradigms).to(pose.dtype),
            one_hot(opponent.squeeze(-1).long(), n_opponents).to(pose.dtype),
        ),
        -1,
    )


class AgentSetEncoder(nn.Module):
    """Agents seen by each navigator (:func:`relative_agents`) -> ``[*B, K, H]``: one MLP for every
    agent, max-pooled over the present ones (zeros when none is), so any number of agents."""

    def __init__(self, hidden: int) -> None:
        super().__init__()
        self.mlp = nn.Sequential(nn.Linear(4, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())

    def forward(self, features: Tensor, present: Tensor) -> Tensor:
        pooled = self.mlp(features).masked_fill(~present[..., None], float("-inf")).amax(-2)
        return torch.where(present.any(-1, keepdim=True), pooled, torch.zeros_like(pooled))


class PrivilegedActorNet(NavigatorActorNet):
    """The navigator actor with the exact state (``model.privileged_actor``: a ceiling, not a robot):
    (lidar, goal_polar, velocity) ``[*B, K, ...]`` and ``("state", ...)`` pose ``[*B, N, 3]``,
    velocity ``[*B, N, 2]``, active ``[*B, N]`` -> pre-tanh (loc, scale), each ``[*B, K, D]``."""

    def __init__(self, n_frames: int, n_beams: int, max_range: float, action_dim: int, extra_dim: int,
                 cfg: ModelConfig | None) -> None:  # fmt: skip
        super().__init__(n_frames, n_beams, max_range, action_dim, extra_dim, cfg)
        hidden = self.cfg.hidden
        self.agents = AgentSetEncoder(hidden)
        self.head = nn.Sequential(
            nn.Linear(2 * hidden, hidden), nn.ReLU(), GaussianHead(hidden, action_dim, self.cfg.init_log_std)
        )

    def forward(self, lidar, goal_polar, velocity, pose, state_velocity, active):
        seen = self.encoder(lidar, goal_polar, velocity)  # [*B, K, H]
        features, present = relative_agents(pose, state_velocity, active, seen.shape[-2])
        return self.head(torch.cat((seen, self.agents(features, present)), -1))


class PrivilegedCriticNet(NavigatorCriticNet):
    """The navigator critic with the privileged state: (lidar, goal_polar, velocity) ``[*B, K, ...]``
    and the ``("state", ...)`` tensors of :func:`privileged_features` -> value ``[*B, K, 1]``."""

    def __init__(self, n_frames: int, n_beams: int, max_range: float, extra_dim: int, cfg: ModelConfig | None,
                 n_adversaries: int, n_paradigms: int, n_opponents: int) -> None:  # fmt: skip
        super().__init__(n_frames, n_beams, max_range, extra_dim, cfg)
        self.n_paradigms, self.n_opponents = n_paradigms, n_opponents
        features = n_adversaries * 5 + 1 + n_paradigms + n_opponents
        hidden = self.cfg.hidden
        self.state_encoder = nn.Sequential(nn.Linear(features, hidden), nn.ReLU())
        self.head = nn.Sequential(nn.Linear(2 * hidden, hidden), nn.ReLU(), ValueHead(hidden))

    def forward(self, lidar, goal_polar, velocity, pose, state_velocity, active, tau, paradigm, opponent):
        seen = self.encoder(lidar, goal_polar, velocity)  # [*B, K, H]
        known = privileged_features(
            pose, state_velocity, active, tau, paradigm, opponent, self.n_paradigms, self.n_opponents
        )
        known = self.state_encoder(known)[..., None, :].expand_as(seen)
        return self.head(torch.cat((seen, known), -1))

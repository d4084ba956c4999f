"""Unicycle kinematics, integrated exactly for a command held constant over one step."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from navrl.sim.geometry import wrap_angle


def unicycle_step(pose: Tensor, velocity: Tensor, dt: float) -> Tensor:
    """Advances poses ``[*B, N, 3]`` (m, m, rad) under commands ``[*B, N, 2]`` (m/s, rad/s) for dt s.

    Along an arc of curvature omega/v the chord has length ``2 v/omega sin(omega dt/2)`` and points
    along the mean heading ``theta + omega dt/2``; ``torch.sinc`` keeps omega -> 0 exact.
    """
    v, omega = velocity[..., 0], velocity[..., 1]
    theta = pose[..., 2]
    half_turn = 0.5 * omega * dt
    chord = v * dt * torch.sinc(half_turn / math.pi)
    mid = theta + half_turn
    x = pose[..., 0] + chord * torch.cos(mid)
    y = pose[..., 1] + chord * torch.sin(mid)
    return torch.stack((x, y, wrap_angle(theta + omega * dt)), dim=-1)


def clip_commands(command: Tensor, low: Tensor, high: Tensor) -> Tensor:
    """Clips commands ``[*B, N, 2]`` into per-agent boxes ``low``/``high`` (broadcastable)."""
    return torch.maximum(torch.minimum(command, high), low)


def heading_command(bearing: Tensor, speed: Tensor | float, omega_max: float, gain: float = 2.0) -> Tensor:
    """Unicycle command ``[..., 2]`` (v m/s, omega rad/s) towards a point at ``bearing [...]`` (rad,
    own frame): omega = gain * bearing saturated at omega_max, v = speed * max(cos bearing, 0)^2
    (0 when it faces away: it turns in place first)."""
    omega = (gain * bearing).clamp(-omega_max, omega_max)
    v = speed * torch.cos(bearing).clamp_min(0.0) ** 2
    return torch.stack((v, omega), dim=-1)

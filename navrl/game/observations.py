"""Observations: the navigator's goal in polar form, the adversaries' noisy privileged view."""

from __future__ import annotations

import torch
from torch import Tensor

from navrl.sim.geometry import polar, to_local_frame


def goal_polar(pose: Tensor, goal: Tensor) -> Tensor:
    """Each agent's own goal ``[*B, K, 2]`` as (distance m, bearing rad) in its frame, poses
    ``[*B, K, 3]`` -> ``[*B, K, 2]``."""
    return polar(to_local_frame(goal.unsqueeze(-2), pose).squeeze(-2))


def adversary_observation(
    pose: Tensor,
    protagonist_goal: Tensor,
    n_navigators: int,
    others: Tensor,
    noise_std: Tensor,
    noise: Tensor,
) -> tuple[Tensor, Tensor]:
    """Noisy positions seen by each adversary, in its own frame.

    pose ``[B, N, 3]`` (adversaries after the K navigators), protagonist_goal ``[B, 2]``, others
    ``[M, N-1]`` (for adversary m, every agent index but its own), noise_std ``[B]`` (m), noise
    ``[B, M, N+1, 2]`` standard normal draws. Returns agents ``[B, M, N-1, 2]`` and goal ``[B, M, 2]``;
    each coordinate gets independent N(0, std^2) noise (isotropic, so adding it in the local frame
    is equivalent to adding it in the world frame).
    """
    b, n, _ = pose.shape
    m = others.shape[0]
    points = torch.cat((pose[..., :2], protagonist_goal[:, None]), dim=1)  # [B, N+1, 2]
    adv_pose = pose[:, n_navigators:]
    local = to_local_frame(points[:, None].expand(b, m, n + 1, 2), adv_pose)  # [B, M, N+1, 2]
    local = local + noise * noise_std[:, None, None, None]
    rows = torch.arange(m, device=pose.device)[:, None]
    return local[:, rows, others], local[:, :, n]

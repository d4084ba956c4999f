"""Reward terms of the Markov game, exactly as the paper writes them (Sec. III-B, III-C).

Each function returns a dict of named terms, each ``[*B, A]``; the reward is their sum.
"""

from __future__ import annotations

import torch
from torch import Tensor

from navrl.config.schema import RewardConfig

NAVIGATOR_TERMS = ("progress", "goal", "collision", "angular", "time")
ADVERSARY_TERMS = ("closing", "hit", "protagonist_progress")


def navigator_reward_terms(
    prev_goal_distance: Tensor,
    goal_distance: Tensor,
    collided: Tensor,
    omega: Tensor,
    cfg: RewardConfig,
    dt: float,
) -> dict[str, Tensor]:
    """Navigator terms ``[*B, K]``: r_d = w_d (d_prev - d), r_g = 15 [d < 0.5], r_c = -15 [collision],
    r_w = w_omega |omega| [|omega| > 1.05] (distances m, omega rad/s), and r_t = w_t dt per step
    under way (``time_weight`` 1/s; 0 in the paper, so the term is off by default)."""
    reached = goal_distance < cfg.goal_radius
    return {
        "progress": cfg.progress_weight * (prev_goal_distance - goal_distance),
        "goal": cfg.goal_reward * reached.to(goal_distance.dtype),
        "collision": cfg.collision_reward * collided.to(goal_distance.dtype),
        "angular": cfg.angular_weight * omega.abs() * (omega.abs() > cfg.angular_threshold),
        "time": torch.full_like(goal_distance, cfg.time_weight * dt),
    }


def adversary_reward_terms(
    prev_distance_to_protagonist: Tensor,
    distance_to_protagonist: Tensor,
    hit_protagonist: Tensor,
    protagonist_progress: Tensor,
    is_blocking: Tensor,
    cfg: RewardConfig,
) -> dict[str, Tensor]:
    """Adversary terms ``[*B, M]``: closing = w_d (d_prev - d) to the protagonist; hit = 15 when this
    adversary touches it; protagonist_progress = -w_d' (protagonist's progress) in blocking rows.

    protagonist_progress ``[*B, 1]`` (m) and is_blocking ``[*B, 1]`` broadcast over adversaries.
    """
    dtype = distance_to_protagonist.dtype
    blocking = -cfg.blocking_progress_weight * protagonist_progress * is_blocking.to(dtype)
    return {
        "closing": cfg.adversary_closing_weight * (prev_distance_to_protagonist - distance_to_protagonist),
        "hit": cfg.adversary_hit_reward * hit_protagonist.to(dtype),
        "protagonist_progress": blocking * torch.ones_like(distance_to_protagonist),
    }

"""Observations: the navigator's goal in polar form, the adversaries' noisy privileged view."""

from __future__ import annotations

import torch
from torch import Tensor

from navrl.sim.geometry import polar, to_local_frame


def goal_polar(pose: Tensor, goal: Tensor) -> Tensor:
    """Each agent's own goal ``[*B, K, 2]`` as (distance m, bearing rad) in its frame, poses
    ``[*B, K, 3]`` -> ``[*B, K, 2]``."""
    return polar(to_local_frame(goal.unsqueeze(-2), pose).squeeze(-2))


def adversary_view_size(n_navigators: int, n_adversaries: int, neighbors: int | None) -> int:
    """Points in each adversary's ``agents`` observation: N-1, or K + neighbors when limited."""
    if neighbors is None:
        return n_navigators + n_adversaries - 1
    return n_navigators + neighbors


def nearest_peers(local: Tensor, peers: Tensor, neighbors: int, present: Tensor | None = None) -> Tensor:
    """The ``neighbors`` other adversaries each adversary sees, in agent order -> ``[B, M, neighbors, 2]``.

    local ``[B, M, N, 2]``: every agent as adversary m sees it (own frame, noisy, m); peers
    ``[M, M-1]``: the agent indices of adversary m's fellow adversaries, ascending; present
    ``[B, N]``: False for adversaries removed from the world (they are picked last). With more
    peers than ``neighbors`` the nearest (by the seen, noisy positions) are kept, in agent order:
    with exactly ``neighbors`` peers this is the full view unchanged, which is what a policy
    trained with neighbors + 1 adversaries saw. With fewer, the missing slots repeat the
    protagonist (agent 0), where the other chasers of the training runs converge too.
    """
    b, m = local.shape[:2]
    rows = torch.arange(m, device=local.device)[:, None]
    seen = local[:, rows, peers]  # [B, M, M-1, 2]
    have = peers.shape[-1]
    if have > neighbors:
        dist = torch.linalg.vector_norm(seen, dim=-1)
        if present is not None:
            dist = dist.masked_fill(~present[:, peers], torch.inf)
        pick = dist.topk(neighbors, dim=-1, largest=False).indices.sort(dim=-1).values
        seen = seen.gather(2, pick[..., None].expand(b, m, neighbors, 2))
    elif have < neighbors:
        seen = torch.cat((seen, local[:, :, :1].expand(b, m, neighbors - have, 2)), dim=2)
    return seen


def adversary_observation(
    pose: Tensor,
    protagonist_goal: Tensor,
    n_navigators: int,
    others: Tensor,
    noise_std: Tensor,
    noise: Tensor,
    neighbors: int | None = None,
    present: Tensor | None = None,
) -> tuple[Tensor, Tensor]:
    """Noisy positions seen by each adversary, in its own frame.

    pose ``[B, N, 3]`` (adversaries after the K navigators), protagonist_goal ``[B, 2]``, others
    ``[M, N-1]`` (for adversary m, every agent index but its own), noise_std ``[B]`` (m), noise
    ``[B, M, N+1, 2]`` standard normal draws. Returns agents ``[B, M, V, 2]`` and goal ``[B, M, 2]``;
    each coordinate gets independent N(0, std^2) noise (isotropic, so adding it in the local frame
    is equivalent to adding it in the world frame). V = N-1 (every other agent, in agent order)
    when ``neighbors`` is None, else K + neighbors: the navigators, then :func:`nearest_peers`
    (``present [B, N]`` marks adversaries still in the world).
    """
    b, n, _ = pose.shape
    m = others.shape[0]
    k = n_navigators
    points = torch.cat((pose[..., :2], protagonist_goal[:, None]), dim=1)  # [B, N+1, 2]
    adv_pose = pose[:, k:]
    local = to_local_frame(points[:, None].expand(b, m, n + 1, 2), adv_pose)  # [B, M, N+1, 2]
    local = local + noise * noise_std[:, None, None, None]
    rows = torch.arange(m, device=pose.device)[:, None]
    if neighbors is None or neighbors == m - 1:
        return local[:, rows, others], local[:, :, n]
    peers = nearest_peers(local[:, :, :n], others[:, k:], neighbors, present)
    return torch.cat((local[:, :, :k], peers), dim=2), local[:, :, n]

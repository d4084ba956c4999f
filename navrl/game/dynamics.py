"""One step of the Markov game as a pure tensor function: commands -> new state, rewards, flags.

Kept free of torchrl and of Python branches on data so that ``torch.compile`` can fuse the whole
step (kinematics, collisions, LIDAR, rewards, adversary view) into a few kernels.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from navrl.config.schema import EnvConfig
from navrl.game.aggressiveness import aggressiveness
from navrl.game.observations import adversary_observation, goal_polar
from navrl.game.rewards import adversary_reward_terms, navigator_reward_terms
from navrl.sim import World, clip_commands, unicycle_step


class GameDynamics(nn.Module):
    """The transition of K navigators and M adversaries (agents ordered navigators first)."""

    def __init__(self, cfg: EnvConfig, world: World, n_navigators: int, n_adversaries: int) -> None:
        super().__init__()
        self.cfg, self.world = cfg, world
        self.k, self.m = n_navigators, n_adversaries
        self.remove_crashed = cfg.adversary_crash == "remove"
        lim = cfg.limits
        device = world.beam_cos.device
        self.register_buffer(
            "nav_low",
            torch.tensor([lim.navigator_v_min, -lim.navigator_omega_max], device=device),
            persistent=False,
        )
        self.register_buffer(
            "nav_high",
            torch.tensor([lim.navigator_v_max, lim.navigator_omega_max], device=device),
            persistent=False,
        )
        n = n_navigators + n_adversaries
        idx = torch.arange(n, device=device).expand(n_adversaries, n)
        keep = idx != (n_navigators + torch.arange(n_adversaries, device=device))[:, None]
        self.register_buffer("adv_others", idx[keep].reshape(n_adversaries, n - 1), persistent=False)

    def adversary_view(
        self, pose: Tensor, goal: Tensor, tau: Tensor, noise: Tensor, present: Tensor | None = None
    ) -> tuple[Tensor, Tensor]:
        """Noisy positions seen by the adversaries: see :func:`adversary_observation`."""
        std = aggressiveness(tau, self.cfg.aggressiveness, check=False).noise_std
        neighbors = self.cfg.adversary_neighbors
        return adversary_observation(
            pose, goal[:, 0], self.k, self.adv_others, std, noise, neighbors, present
        )

    def reset_observations(
        self,
        pose: Tensor,
        goal: Tensor,
        half: Tensor,
        tau: Tensor,
        lidar_normal: Tensor | None,
        lidar_uniform: Tensor | None,
        noise: Tensor | None,
    ) -> dict[str, Tensor]:
        """What freshly placed rows ``[R]`` observe (every agent present): goal distances ``[R, K]``
        (m) and polar goals ``[R, K, 2]``, the first LIDAR scan ``[R, K, n_beams]``, and with
        adversaries their distances to the protagonist ``[R, M]`` and their noisy view
        (``adv_agents``, ``adv_goal``)."""
        k = self.k
        out = {
            "goal_dist": torch.linalg.vector_norm(pose[:, :k, :2] - goal, dim=-1),
            "goal_polar": goal_polar(pose[:, :k], goal),
            "scan": self.world.scan(pose, half, k, None, lidar_normal, lidar_uniform),
        }
        if self.m:
            out["adv_dist"] = torch.linalg.vector_norm(pose[:, k:, :2] - pose[:, :1, :2], dim=-1)
            present = torch.ones_like(half, dtype=torch.bool)
            out["adv_agents"], out["adv_goal"] = self.adversary_view(pose, goal, tau, noise, present)
        return out

    def forward(
        self,
        pose: Tensor,
        half: Tensor,
        goal: Tensor,
        goal_dist: Tensor,
        adv_dist: Tensor,
        active: Tensor,
        scans: Tensor,
        tau: Tensor,
        is_blocking: Tensor,
        steps: Tensor,
        nav_cmd: Tensor,
        adv_cmd: Tensor | None,
        noise: Tensor | None,
        lidar_normal: Tensor | None = None,
        lidar_uniform: Tensor | None = None,
    ) -> dict[str, Tensor | dict[str, Tensor]]:
        """Advances every row by dt. Shapes as in the env's buffers (``[B, N, 3]`` poses, ...);
        ``lidar_normal`` / ``lidar_uniform`` ``[B, K, R]``: the draws of a noisy LIDAR (else None)."""
        k, m, ec = self.k, self.m, self.cfg
        nav_active = active[:, :k]
        nav_vel = clip_commands(nav_cmd.to(pose.dtype), self.nav_low, self.nav_high)
        nav_vel = nav_vel * nav_active[..., None]
        velocity = nav_vel
        if m:
            v_max = aggressiveness(tau, ec.aggressiveness, check=False).max_speed
            w = ec.limits.adversary_omega_max
            high = torch.stack((v_max, torch.full_like(v_max, w)), -1)[:, None]
            low = torch.stack((torch.zeros_like(v_max), torch.full_like(v_max, -w)), -1)[:, None]
            adv_vel = clip_commands(adv_cmd.to(pose.dtype), low, high) * active[:, k:, None]
            velocity = torch.cat((nav_vel, adv_vel), dim=1)
        new_pose = unicycle_step(pose, velocity, ec.dt)
        # Adversaries removed after a crash (active False) have left the world; navigators that
        # finished (multi-robot rows) stay as static obstacles.
        present = active if m else None
        contacts = self.world.contacts(new_pose, half, present)
        collided = (contacts.agents[:, :k].any(-1) | contacts.static[:, :k]) & nav_active
        new_goal_dist = torch.linalg.vector_norm(new_pose[:, :k, :2] - goal, dim=-1)
        terms = navigator_reward_terms(goal_dist, new_goal_dist, collided, nav_vel[..., 1], ec.rewards, ec.dt)
        nav_info = {name: t * nav_active for name, t in terms.items()}
        arrived = (new_goal_dist < ec.rewards.goal_radius) & nav_active
        nav_info["arrived"], nav_info["collided"] = arrived, collided
        out: dict[str, Tensor | dict[str, Tensor]] = {}
        if m:
            new_adv_dist = torch.linalg.vector_norm(new_pose[:, k:, :2] - new_pose[:, :1, :2], dim=-1)
            adv_active = active[:, k:]
            terms = adversary_reward_terms(
                adv_dist,
                new_adv_dist,
                contacts.agents[:, k:, 0],
                (goal_dist - new_goal_dist)[:, :1],
                is_blocking[:, None],
                ec.rewards,
            )
            adv_info = {name: t * adv_active for name, t in terms.items()}
            crashed = contacts.agents[:, k:, k:].any(-1) | contacts.static[:, k:]  # [B, M]
            adv_info["crashed"] = crashed
            out["adv_info"] = adv_info
            terminated = collided[:, 0] | arrived[:, 0]
            if self.remove_crashed:
                out["active"] = torch.cat((active[:, :k], adv_active & ~crashed), dim=1)
            else:
                terminated = terminated | crashed.any(-1)
                out["active"] = active
            out["adv_dist"] = new_adv_dist
            out["adv_agents"], out["adv_goal"] = self.adversary_view(
                new_pose, goal, tau, noise, out["active"]
            )
        else:
            still = nav_active & ~(arrived | collided)
            terminated = ~still.any(-1)
            out["active"] = still
            out["adv_dist"] = adv_dist
        new_steps = steps + 1
        scan = self.world.scan(new_pose, half, k, out["active"] if m else None, lidar_normal, lidar_uniform)
        out |= {
            "pose": new_pose,
            "velocity": velocity,
            "goal_dist": new_goal_dist,
            # In the compiled kernel rather than eagerly in the env's output (~8 small ops a step).
            "goal_polar": goal_polar(new_pose[:, :k], goal),
            "steps": new_steps,
            "scans": torch.cat((scans[:, :, 1:], scan.unsqueeze(-2)), dim=-2),
            "terminated": terminated,
            "truncated": (new_steps >= ec.max_steps) & ~terminated,
            "nav_info": nav_info,
        }
        return out

"""A predictive-sampling planner with the privileged state: the ceiling row of the robustness suite.

It reads what no LIDAR robot has (every agent's exact pose and velocity, the adversaries' v_max)
and predicts the adversaries with the scripted strategies' own equations, so it measures how much
of a scenario is winnable by a controller that anticipates those strategies; it is not meant for
a robot. Batched over rows and candidates: ``[B, C, N, ...]`` with C = n_speeds x n_turns.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

from navrl.config.controller_schema import OracleConfig
from navrl.config.schema import EnvConfig
from navrl.game.aggressiveness import aggressiveness
from navrl.game.scripted import ScriptedAdversary
from navrl.sim import unicycle_step

NAV = "navigator"


def command_grid(env: EnvConfig, n_speeds: int, n_turns: int) -> Tensor:
    """Every (v m/s, omega rad/s) pair ``[n_speeds * n_turns, 2]`` of evenly spaced values over the
    robot's command box: the planners' candidate commands."""
    lim = env.limits
    v = torch.linspace(lim.navigator_v_min, lim.navigator_v_max, n_speeds)
    w = torch.linspace(-lim.navigator_omega_max, lim.navigator_omega_max, n_turns)
    return torch.cartesian_prod(v, w)


class OraclePlanner(TensorDictModuleBase):
    """Writes ``("navigator", "action")`` ``[B, 1, 2]`` for the protagonist (agent 0) of
    adversarial rows from ``("state", ...)``: see :class:`~navrl.config.controller_schema.OracleConfig`."""

    def __init__(self, env: EnvConfig, cfg: OracleConfig) -> None:
        super().__init__()
        self.env, self.cfg = env, cfg
        grid = command_grid(env, cfg.n_speeds, cfg.n_turns)
        self.register_buffer("candidates", grid, persistent=False)  # [C, 2]
        self.scripted = ScriptedAdversary(env)
        self.in_keys = [("state", k) for k in ("pose", "velocity", "goal", "half_size", "tau", "active")]
        self.in_keys.append(("navigator", "observation", "velocity"))
        self.out_keys = [(NAV, "action")]

    def _adversary_commands(
        self, model: str, pose: Tensor, velocity: Tensor, goal: Tensor, tau: Tensor
    ) -> Tensor:
        """Predicted adversary commands ``[R, M, 2]`` under ``model`` for flat rows R."""
        if model == "constant_velocity":
            return velocity[:, 1:]
        r = pose.shape[0]
        state = TensorDict(
            {
                "pose": pose,
                "velocity": velocity,
                "goal": goal,
                "tau": tau[:, None],
                "opponent": torch.zeros(r, 1, dtype=torch.int64, device=pose.device),
                "opponent_draw": torch.full((r, 1), 0.5, device=pose.device),
            },
            [r],
        )
        return self.scripted.commands(state, (model,))[:, :, 0]

    def _cost(self, model: str, pose: Tensor, velocity: Tensor, goal: Tensor, half: Tensor, tau: Tensor,
              present: Tensor) -> Tensor:  # fmt: skip
        """Cost ``[B, C]`` of every candidate under one adversary model."""
        cfg, b, c = self.cfg, pose.shape[0], self.candidates.shape[0]
        n = pose.shape[1]
        flat = b * c
        p = pose[:, None].expand(b, c, n, 3).reshape(flat, n, 3)
        vel = velocity[:, None].expand(b, c, n, 2).reshape(flat, n, 2).clone()
        g = goal[:, None].expand(b, c, *goal.shape[1:]).reshape(flat, *goal.shape[1:])
        t = tau[:, None].expand(b, c).reshape(flat)
        reach = (half[:, :1] + half[:, 1:]).repeat_interleave(c, 0) * 1.42  # square corners, m
        alive = present[:, 1:].repeat_interleave(c, 0)
        cmd = self.candidates.repeat(b, 1)  # [flat, 2]
        v_max = aggressiveness(t, self.env.aggressiveness, check=False).max_speed
        w_max = self.env.limits.adversary_omega_max
        start = torch.linalg.vector_norm(p[:, 0, :2] - g[:, 0], dim=-1)
        cost = torch.zeros(flat, device=pose.device)
        hit = torch.zeros(flat, dtype=torch.bool, device=pose.device)
        wall = self.env.arena.size / 2 - half[:, 0].repeat_interleave(c, 0)
        for step in range(cfg.horizon_steps):
            adv = self._adversary_commands(model, p, vel, g, t)
            speed = adv[..., 0].clamp_min(0.0).minimum(v_max[:, None])
            adv = torch.stack((speed, adv[..., 1].clamp(-w_max, w_max)), -1)
            vel = torch.cat((cmd[:, None], adv), dim=1)
            p = unicycle_step(p, vel, cfg.prediction_dt)
            gap = torch.linalg.vector_norm(p[:, 1:, :2] - p[:, :1, :2], dim=-1) - reach  # [flat, M]
            gap = gap.masked_fill(~alive, torch.inf).amin(-1)
            out = (p[:, 0, :2].abs() > wall[:, None]).any(-1)
            now = ((gap < 0) | out) & ~hit
            # An earlier collision costs more: it leaves less room to react.
            cost += now * cfg.collision_cost * (1.0 - step / (2 * cfg.horizon_steps))
            hit |= now
            cost += cfg.clearance_weight * (cfg.margin - gap).clamp(0.0, cfg.margin) * cfg.prediction_dt
        end = torch.linalg.vector_norm(p[:, 0, :2] - g[:, 0], dim=-1)
        cost -= cfg.progress_weight * (start - end)
        return cost.reshape(b, c)

    @torch.no_grad()
    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td -> td with the planned ``("navigator", "action")``."""
        s = td["state"]
        pose, velocity, goal, half = s["pose"], s["velocity"], s["goal"], s["half_size"]
        tau, present = s["tau"].squeeze(-1), s["active"]
        k = td[NAV, "observation", "velocity"].shape[-2]
        if k != 1 or pose.shape[1] == k:
            raise ValueError(
                "the oracle plans for one protagonist against adversaries: use it in adversarial scenarios"
            )
        if self.cfg.sensing == "lidar_range":
            # The nearest corner of each square within max_range: what a scan could return at most.
            gap = torch.linalg.vector_norm(pose[:, 1:, :2] - pose[:, :1, :2], dim=-1) - half[:, 1:] * 2**0.5
            present = torch.cat((present[:, :1], present[:, 1:] & (gap <= self.env.lidar.max_range)), 1)
        worst = torch.stack(
            [self._cost(m, pose, velocity, goal, half, tau, present) for m in self.cfg.models]
        ).amax(0)  # [B, C]
        best = self.candidates[worst.argmin(-1)]  # [B, 2]
        td.set((NAV, "action"), best[:, None].to(pose.dtype))
        return td


def oracle_controller(env: EnvConfig, cfg: OracleConfig) -> OraclePlanner:
    """The planner as a controller (see :class:`OraclePlanner`)."""
    return OraclePlanner(env, cfg)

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

from navrl.config.controller_schema import OracleConfig, SamplingPlannerConfig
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


def predicted_commands(
    scripted: ScriptedAdversary, model: str, pose: Tensor, velocity: Tensor, goal: Tensor,
    tau: Tensor | None, max_speed: Tensor,
) -> Tensor:  # fmt: skip
    """Predicted adversary commands ``[R, M, 2]`` under ``model`` for flat rows R: a scripted
    strategy at each adversary's ``max_speed [R, M]`` m/s (at ``v_max(tau [R])`` when tau is given),
    or constant velocity."""
    if model == "constant_velocity":
        return velocity[:, 1:]
    r = pose.shape[0]
    values = {
        "pose": pose,
        "velocity": velocity,
        "goal": goal,
        "opponent": torch.zeros(r, 1, dtype=torch.int64, device=pose.device),
        "opponent_draw": torch.full((r, 1), 0.5, device=pose.device),
    }
    if tau is not None:
        values["tau"] = tau[:, None]
    else:
        values["tau"] = torch.ones(r, 1, device=pose.device)
        values["max_speed"] = max_speed
    return scripted.commands(TensorDict(values, [r]), (model,))[:, :, 0]


def command_schedule(cfg: SamplingPlannerConfig, candidates: Tensor, rows: int) -> Tensor:
    """The robot's command at each prediction step ``[rows * C, H, 2]`` of candidates ``[C, 2]``,
    ``[rows, C, 2]`` (held for the H = ``cfg.horizon_steps`` steps) or ``[rows, C, H, 2]``."""
    h = cfg.horizon_steps
    if candidates.dim() == 4:
        return candidates.reshape(-1, h, 2)
    cmd = candidates.repeat(rows, 1) if candidates.dim() == 2 else candidates.reshape(-1, 2)
    return cmd[:, None].expand(cmd.shape[0], h, 2)


def static_gaps(
    cfg: SamplingPlannerConfig, candidates: Tensor, pose: Tensor, half: Tensor, static: Tensor,
    static_present: Tensor,
) -> Tensor:  # fmt: skip
    """Clearance (m) of the robot's square to the nearest present static point at each prediction
    step ``[B * C, H]`` under each candidate (see :func:`rollout_costs`): the robot's path does not
    depend on how people are predicted, so one computation serves every model."""
    b = pose.shape[0]
    schedule = command_schedule(cfg, candidates, b)
    c = schedule.shape[0] // b
    p = pose[:, None, :1].expand(b, c, 1, 3).reshape(b * c, 1, 3)
    points = static.repeat_interleave(c, 0)  # [flat, P, 2]
    robot_reach = half[:, 0].repeat_interleave(c, 0)[:, None] * 1.42
    solid = static_present.repeat_interleave(c, 0)
    gaps = []
    for step in range(cfg.horizon_steps):
        p = unicycle_step(p, schedule[:, step, None], cfg.prediction_dt)
        to_points = torch.linalg.vector_norm(points - p[:, :1, :2], dim=-1) - robot_reach
        gaps.append(to_points.masked_fill(~solid, torch.inf).amin(-1))
    return torch.stack(gaps, -1)


def rollout_costs(
    cfg: SamplingPlannerConfig, candidates: Tensor, scripted: ScriptedAdversary, model: str, pose: Tensor,
    velocity: Tensor, goal: Tensor, half: Tensor, present: Tensor, *, v_max: Tensor,
    tau: Tensor | None = None, wall: Tensor | None = None, static_gap: Tensor | None = None,
    with_hits: bool = False,
) -> Tensor | tuple[Tensor, Tensor]:  # fmt: skip
    """Cost ``[B, C]`` of holding each candidate command (``[C, 2]``, or ``[B, C, 2]`` per row, or
    ``[B, C, H, 2]``: one for each of the H = ``cfg.horizon_steps`` steps) for H steps of
    ``cfg.prediction_dt`` s, the adversaries (agents 1.., ``v_max [B, M]`` m/s) predicted by one
    ``model``. pose ``[B, N, 3]``, velocity ``[B, N, 2]``
    (v, omega), goal ``[B, 1, 2]``, half and present ``[B, N]``; ``wall [B]``: the robot's |x|,
    |y| bound (m) or None; ``static_gap [B * C, H]``: the robot's clearance (m) to static points it
    must not touch (:func:`static_gaps`, computed once for every model). ``with_hits``: also
    whether each command collides ``[B, C]`` bool."""
    b, c = pose.shape[0], candidates.shape[-3 if candidates.dim() == 4 else -2]
    n = pose.shape[1]
    flat = b * c
    p = pose[:, None].expand(b, c, n, 3).reshape(flat, n, 3)
    vel = velocity[:, None].expand(b, c, n, 2).reshape(flat, n, 2).clone()
    g = goal[:, None].expand(b, c, *goal.shape[1:]).reshape(flat, *goal.shape[1:])
    t = tau[:, None].expand(b, c).reshape(flat) if tau is not None else None
    speed_cap = v_max.repeat_interleave(c, 0)  # [flat, M]
    reach = (half[:, :1] + half[:, 1:]).repeat_interleave(c, 0) * 1.42  # square corners, m
    alive = present[:, 1:].repeat_interleave(c, 0)
    schedule = command_schedule(cfg, candidates, b)  # [flat, H, 2]
    w_max = scripted.env.limits.adversary_omega_max
    start = torch.linalg.vector_norm(p[:, 0, :2] - g[:, 0], dim=-1)
    cost = torch.zeros(flat, device=pose.device)
    hit = torch.zeros(flat, dtype=torch.bool, device=pose.device)
    bound = wall.repeat_interleave(c, 0) if wall is not None else None
    for step in range(cfg.horizon_steps):
        adv = predicted_commands(scripted, model, p, vel, g, t, speed_cap)
        speed = adv[..., 0].clamp_min(0.0).minimum(speed_cap)
        adv = torch.stack((speed, adv[..., 1].clamp(-w_max, w_max)), -1)
        vel = torch.cat((schedule[:, step, None], adv), dim=1)
        p = unicycle_step(p, vel, cfg.prediction_dt)
        gap = torch.linalg.vector_norm(p[:, 1:, :2] - p[:, :1, :2], dim=-1) - reach  # [flat, M]
        gap = gap.masked_fill(~alive, torch.inf).amin(-1)
        if static_gap is not None:
            gap = gap.minimum(static_gap[:, step])
        out = (p[:, 0, :2].abs() > bound[:, None]).any(-1) if bound is not None else torch.zeros_like(hit)
        now = ((gap < 0) | out) & ~hit
        # An earlier collision costs more: it leaves less room to react.
        cost += now * cfg.collision_cost * (1.0 - step / (2 * cfg.horizon_steps))
        hit |= now
        cost += cfg.clearance_weight * (cfg.margin - gap).clamp(0.0, cfg.margin) * cfg.prediction_dt
    end = torch.linalg.vector_norm(p[:, 0, :2] - g[:, 0], dim=-1)
    cost -= cfg.progress_weight * (start - end)
    return (cost.reshape(b, c), hit.reshape(b, c)) if with_hits else cost.reshape(b, c)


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

    def _cost(self, model: str, pose: Tensor, velocity: Tensor, goal: Tensor, half: Tensor, tau: Tensor,
              present: Tensor) -> Tensor:  # fmt: skip
        """Cost ``[B, C]`` of every candidate under one adversary model."""
        v_max = aggressiveness(tau, self.env.aggressiveness, check=False).max_speed
        wall = self.env.arena.size / 2 - half[:, 0]
        return rollout_costs(
            self.cfg, self.candidates, self.scripted, model, pose, velocity, goal, half, present,
            v_max=v_max[:, None].expand(-1, pose.shape[1] - 1), tau=tau, wall=wall,
        )  # fmt: skip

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

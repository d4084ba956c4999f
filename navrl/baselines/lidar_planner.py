"""The oracle's predictive-sampling planner on what the robot itself senses: a deployable baseline.

It reads only the navigator's observation (LIDAR frames, goal in polar coordinates, its own
velocity), finds the people around it (:func:`~navrl.baselines.lidar_tracks.track_obstacles`) and
scores the oracle's candidate commands against the worst of the same generic predictions
(pursuit, interception, a goal-line blocker, constant velocity), each person at its observed
speed clamped to ``speed_bounds``. Everything is in the robot's current frame; the walls it knows
are the static points its scan shows. Batched over rows ``[B, ...]``; one protagonist per row
(agent 0), as the oracle.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

from navrl.baselines.lidar_tracks import track_obstacles
from navrl.baselines.oracle import command_grid, rollout_costs, static_gaps
from navrl.config.controller_schema import LidarPlannerConfig
from navrl.config.schema import EnvConfig
from navrl.game.scripted import ScriptedAdversary

NAV = "navigator"
OBS_KEYS = [(NAV, "observation", k) for k in ("lidar", "goal_polar", "velocity")]


class LidarPlanner(TensorDictModuleBase):
    """Writes ``("navigator", "action")`` ``[B, K, 2]`` from ``("navigator", "observation", ...)``
    only: see :class:`~navrl.config.controller_schema.LidarPlannerConfig`."""

    def __init__(self, env: EnvConfig, cfg: LidarPlannerConfig) -> None:
        super().__init__()
        self.env, self.cfg = env, cfg
        grid = command_grid(env, cfg.n_speeds, cfg.n_turns)
        self.register_buffer("candidates", grid, persistent=False)  # [C, 2]
        self.scripted = ScriptedAdversary(env)
        self.in_keys = list(OBS_KEYS)
        self.out_keys = [(NAV, "action")]
        self.guide: TensorDictModuleBase | None = None

    def bind_guide(self, guide: TensorDictModuleBase) -> None:
        """Plans around ``guide``'s command (``cfg.guide``: a navigator policy's deterministic
        command, read from the same observation): kept unless it scores ``cfg.guide_slack`` worse
        than the best candidate."""
        self.guide = guide

    def robot_frame_state(self, lidar: Tensor, goal_polar: Tensor, velocity: Tensor) -> dict[str, Tensor]:
        """The planner's view of rows ``[B]`` (one robot each: lidar ``[B, F, R]`` m, goal_polar
        ``[B, 2]`` (m, rad), velocity ``[B, 2]``): pose, velocity, goal, half_size, present, v_max
        and static points in the robot's frame (the robot at the origin facing +x)."""
        cfg, env = self.cfg, self.env
        tracks = track_obstacles(
            lidar,
            velocity,
            env.dt,
            env.lidar.max_range,
            segment_gap=cfg.segment_gap,
            max_obstacle_width=cfg.max_obstacle_width,
            half_size=(cfg.half_size[0], cfg.half_size[1]),
            max_tracks=cfg.max_tracks,
            gate_speed=cfg.speed_bounds[1],
        )
        b = lidar.shape[0]
        speed = torch.linalg.vector_norm(tracks.velocity, dim=-1)  # [B, S]
        # A person standing still is taken to face the robot: the worst case for a chaser.
        facing = torch.atan2(-tracks.position[..., 1], -tracks.position[..., 0])
        course = torch.atan2(tracks.velocity[..., 1], tracks.velocity[..., 0])
        heading = torch.where(speed > cfg.moving_speed, course, facing)
        zeros = lidar.new_zeros(b, 1)
        pose = torch.cat(
            (torch.stack((zeros, zeros, zeros), -1), torch.cat((tracks.position, heading[..., None]), -1)), 1
        )
        vel = torch.cat((velocity[:, None], torch.stack((speed, torch.zeros_like(speed)), -1)), 1)
        d, a = goal_polar[:, 0], goal_polar[:, 1]
        goal = torch.stack((d * torch.cos(a), d * torch.sin(a)), -1)[:, None]
        half = torch.cat((lidar.new_full((b, 1), env.limits.navigator_half_size), tracks.half_size), 1)
        present = torch.cat((torch.ones_like(zeros, dtype=torch.bool), tracks.present), 1)
        v_max = speed.clamp(cfg.speed_bounds[0], cfg.speed_bounds[1])
        # Tracks come nearest first, the present ones before the rest: plan only over as many as
        # some row has (a host sync, like the scan's segments, worth it: the rollout is the cost).
        s_used = max(int(tracks.present.sum(-1).max()), 1)
        kept = slice(0, 1 + s_used)
        pose, vel, half, present = pose[:, kept], vel[:, kept], half[:, kept], present[:, kept]
        v_max = v_max[:, :s_used]
        # A person standing still is also its hits: its exact extent now, whatever it does next.
        standing = tracks.present & (speed <= cfg.moving_speed)
        owner = tracks.slot.clamp_min(0)
        solid = tracks.static_present | ((tracks.slot >= 0) & standing.gather(1, owner))
        # The nearest static points only: the far ones cannot be reached within the horizon.
        p = min(cfg.static_points, tracks.static.shape[1])
        reach = torch.linalg.vector_norm(tracks.static, dim=-1).masked_fill(~solid, math.inf)
        near = reach.topk(p, dim=-1, largest=False).indices
        static = tracks.static.gather(1, near[..., None].expand(b, p, 2))
        static_present = solid.gather(1, near)
        # Points farther than the robot can drive within the horizon, plus its corner and the
        # clearance margin, can add no cost at all: dropping them changes no score.
        travel = env.limits.navigator_v_max * cfg.horizon_steps * cfg.prediction_dt
        horizon_reach = travel + env.limits.navigator_half_size * 1.42 + cfg.margin
        static_present &= static.norm(dim=-1) <= horizon_reach
        # Nearest first, so the points kept are a prefix of each row: plan over the longest one.
        p_used = int(static_present.sum(-1).max())
        static, static_present = static[:, :p_used], static_present[:, :p_used]
        return {"pose": pose, "velocity": vel, "goal": goal, "half_size": half, "present": present,
                "v_max": v_max, "static": static, "static_present": static_present}  # fmt: skip

    @staticmethod
    def _with_facing_twins(view: dict[str, Tensor]) -> dict[str, Tensor]:
        """``view`` with every person doubled: itself and a twin at its spot facing the robot."""
        pose = view["pose"]
        people = pose[:, 1:]
        facing = torch.atan2(-people[..., 1], -people[..., 0])
        twins = torch.cat((people[..., :2], facing[..., None]), -1)
        out = dict(view)
        out["pose"] = torch.cat((pose, twins), 1)
        out["velocity"] = torch.cat((view["velocity"], view["velocity"][:, 1:]), 1)
        out["half_size"] = torch.cat((view["half_size"], view["half_size"][:, 1:]), 1)
        out["present"] = torch.cat((view["present"], view["present"][:, 1:]), 1)
        out["v_max"] = torch.cat((view["v_max"], view["v_max"]), 1)
        return out

    @torch.no_grad()
    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td -> td with the planned ``("navigator", "action")`` for every navigator of every row."""
        lidar = td[NAV, "observation", "lidar"]  # [B, K, F, R]
        goal_polar, velocity = td[NAV, "observation", "goal_polar"], td[NAV, "observation", "velocity"]
        lead = lidar.shape[:-2]
        candidates = options = self.candidates
        n_grid, horizon = self.candidates.shape[0], self.cfg.horizon_steps
        if self.guide is not None:
            proposal = self.guide(td.select(*OBS_KEYS).clone())[NAV, "action"].reshape(-1, 1, 2)
            grid = options.expand(proposal.shape[0], *options.shape)
            candidates = options = torch.cat((grid, proposal.to(grid.dtype)), 1)  # [B*K, C + 1, 2]
            if self.cfg.guide_override == "escape":
                # ... and the guide's command for escape_steps, then each grid command: its ways out.
                k, b = self.cfg.escape_steps, grid.shape[0]
                held = options[:, :, None].expand(b, n_grid + 1, horizon, 2)
                escapes = torch.cat(
                    (proposal[:, :, None].expand(b, n_grid, k, 2).to(grid.dtype),
                     grid[:, :, None].expand(b, n_grid, horizon - k, 2)), 2,
                )  # fmt: skip
                candidates = torch.cat((held, escapes), 1)  # [B*K, 2C + 1, H, 2]
        view = self.robot_frame_state(
            lidar.flatten(0, -3), goal_polar.flatten(0, -2), velocity.flatten(0, -2)
        )
        static_gap = None
        if bool(view["static_present"].any()):
            args = (view["pose"], view["half_size"], view["static"], view["static_present"])
            static_gap = static_gaps(self.cfg, candidates, *args)  # the same for every model
        # A scan shows where a person is going, not where it faces: the strategies' predictions
        # also try each moving person facing the robot (a twin at the same spot), the worst case
        # of a chaser's turn; constant velocity keeps the seen course.
        twin = self._with_facing_twins(view) if self.cfg.facing_twins else view

        def cost(model: str, v: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
            return rollout_costs(
                self.cfg,
                candidates,
                self.scripted,
                model,
                v["pose"],
                v["velocity"],
                v["goal"],
                v["half_size"],
                v["present"],
                v_max=v["v_max"],
                static_gap=static_gap,
                with_hits=True,
            )

        scored = {
            model: cost(model, view if model == "constant_velocity" else twin)
            for model in dict.fromkeys([*self.cfg.models, "constant_velocity"])
        }  # each ([B*K, C] cost, [B*K, C] collides)
        worst = torch.stack([scored[m][0] for m in self.cfg.models]).amax(0)
        # Where every command fails the worst case, the one that survives people keeping their
        # velocity is the sensible pick: the nominal prediction breaks the tie.
        worst = worst + self.cfg.nominal_weight * scored["constant_velocity"][0]
        if self.guide is None:
            best = candidates[worst.argmin(-1)]
        else:
            pick = worst[:, :n_grid].argmin(-1)
            keep = worst[:, n_grid] <= worst.gather(1, pick[:, None]).squeeze(1) + self.cfg.guide_slack
            collides = torch.stack([scored[m][1] for m in self.cfg.models]).any(0)
            if self.cfg.guide_override == "escape":
                # The guide stands while some way out survives every model after its command, or
                # where no command is predicted collision-free (then the planner knows no better).
                way_out = ~collides[:, n_grid:].all(-1)
                keep = way_out | collides.gather(1, pick[:, None]).squeeze(1)
            if self.cfg.guide_override in ("safe", "safe_nominal"):
                unsafe_pick = collides.gather(1, pick[:, None]).squeeze(1)
                if self.cfg.guide_override == "safe_nominal":
                    # ... or where the guide's command collides even with everyone keeping their
                    # velocity, and the pick does not.
                    nominal_hit = scored["constant_velocity"][1]
                    rescue = nominal_hit[:, n_grid] & ~nominal_hit.gather(1, pick[:, None]).squeeze(1)
                    unsafe_pick &= ~rescue
                if self.cfg.doomed_slack is not None:
                    # ... unless the pick's collision comes enough later: time to react.
                    doomed_pick = worst.gather(1, pick[:, None]).squeeze(1)
                    unsafe_pick &= worst[:, n_grid] <= doomed_pick + self.cfg.doomed_slack
                keep |= unsafe_pick
            pick = torch.where(keep, torch.full_like(pick, n_grid), pick)
            best = options.gather(1, pick[:, None, None].expand(-1, 1, 2)).squeeze(1)
        td.set((NAV, "action"), best.reshape(*lead, 2).to(lidar.dtype))
        return td


def lidar_planner_controller(env: EnvConfig, cfg: LidarPlannerConfig) -> LidarPlanner:
    """The planner as a controller (see :class:`LidarPlanner`)."""
    return LidarPlanner(env, cfg)

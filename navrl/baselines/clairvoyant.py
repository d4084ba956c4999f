"""A rollout planner whose model is the game itself: the suite's tightest ceiling row.

Where :mod:`navrl.baselines.oracle` predicts the adversaries with hand-written equations, this
planner branches every running episode into copies of its exact state (``NavigationGame.load_state``
on its own env) and plays each candidate command ahead against the cell's own adversary driver:
the same networks (with fresh perception noise and sampled actions) or scripted strategies. What
it cannot win, a controller of this robot that reacts within ``horizon_steps`` would need luck to
win. It is not meant for a robot. Batched: one row of its env per (episode, candidate, sample).
"""

from __future__ import annotations

import dataclasses
import math

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

from navrl.baselines.oracle import command_grid
from navrl.baselines.straight import straight_to_goal_command
from navrl.config.controller_schema import ClairvoyantConfig
from navrl.config.schema import EnvConfig, GameConfig
from navrl.game import NavigationGame

NAV, ADV = "navigator", "adversary"
ONE_PROTAGONIST = (
    "the clairvoyant planner plans for one protagonist against adversaries: use it in adversarial scenarios"
)


class ClairvoyantPlanner(TensorDictModuleBase):
    """Writes ``("navigator", "action")`` ``[B, 1, 2]`` for the protagonist of adversarial rows from
    ``("state", ...)`` and the adversaries' current observation; see
    :class:`~navrl.config.controller_schema.ClairvoyantConfig`. Needs :meth:`bind` first."""

    def __init__(self, env: EnvConfig, cfg: ClairvoyantConfig) -> None:
        super().__init__()
        self.env, self.cfg = env, cfg
        grid = command_grid(env, cfg.n_speeds, cfg.n_turns)  # [Q, 2]
        commands, commits = [], []
        for steps in dict.fromkeys(cfg.commit_steps):  # commit 0: one candidate, straight to the goal
            held = grid if steps else grid[:1]
            commands.append(held)
            commits.append(torch.full((held.shape[0],), steps, dtype=torch.int64))
        self.register_buffer("candidate_command", torch.cat(commands), persistent=False)  # [C, 2]
        self.register_buffer("candidate_commit", torch.cat(commits), persistent=False)  # [C]
        self.game: GameConfig | None = None
        self.adversary: TensorDictModuleBase | None = None
        self._sims: dict[int, NavigationGame] = {}
        self.in_keys = [("state", k) for k in ("pose", "velocity", "goal", "half_size", "tau", "active")]
        self.in_keys.append((ADV, "observation"))
        self.out_keys = [(NAV, "action")]

    def bind(self, game: GameConfig, adversary: TensorDictModuleBase | None) -> ClairvoyantPlanner:
        """Gives the planner the cell's game and adversary driver, its model of what happens next."""
        if adversary is None or game.scenario.layout != "adversarial" or game.scenario.n_adversaries < 1:
            raise ValueError(ONE_PROTAGONIST)
        self.game, self.adversary, self._sims = game, adversary, {}
        return self

    def _sim(self, rows: int) -> NavigationGame:
        """The planner's own env of ``rows`` rows (one per power-of-two size, built once)."""
        sim = self._sims.get(rows)
        if sim is None:
            assert self.game is not None
            env = self.game.env
            env = dataclasses.replace(
                env, lidar=dataclasses.replace(env.lidar, n_beams=self.cfg.lidar_beams), compile=False
            )
            game = dataclasses.replace(self.game, env=env, num_envs=rows, seed=self.game.seed + rows)
            sim = self._sims[rows] = NavigationGame(game)
        return sim

    def _plan(self, td: TensorDictBase, episodes: Tensor) -> Tensor:
        """The chosen first command ``[P, 2]`` for each row index in ``episodes [P]``."""
        cfg, lim = self.cfg, self.env.limits
        c, s, h_max = self.candidate_command.shape[0], cfg.samples, cfg.horizon_steps
        flat = episodes.repeat_interleave(c * s)  # row r: episode r // (C S), candidate (r // S) % C
        r = flat.numel()
        sim = self._sim(r)
        out = sim.load_state(td.get("state")[flat])
        # The adversaries' first action reads what they see now (the cell env's noise), not a redraw.
        out.set((ADV, "observation"), td.get((ADV, "observation"))[flat])
        candidate = torch.arange(c, device=flat.device).repeat_interleave(s).repeat(episodes.numel())
        command = self.candidate_command.to(flat.device)[candidate][:, None]  # [R, 1, 2]
        commit = self.candidate_commit.to(flat.device)[candidate]
        state = out.get("state")
        reach = (state["half_size"][:, :1] + state["half_size"][:, 1:]) * math.sqrt(2.0)  # corners, m
        start = out.get((NAV, "observation", "goal_polar"))[:, 0, 0]
        end = start.clone()
        cost = torch.zeros(r, device=flat.device)
        ended = torch.zeros(r, dtype=torch.bool, device=flat.device)
        first = torch.empty(0)  # the command of step 0, set in the loop (horizon_steps >= 1)
        for h in range(h_max):
            to_goal = straight_to_goal_command(
                out.get((NAV, "observation", "goal_polar")), lim.navigator_v_max, lim.navigator_omega_max
            )
            nav = torch.where((h < commit)[:, None, None], command, to_goal)
            if h == 0:
                first = nav[:, 0]
            out.set((NAV, "action"), nav)
            out = self.adversary(out)
            nxt = sim.step(out).get("next")
            going = ~ended
            # Earlier outcomes weigh more: a collision leaves less room to react, an arrival is sooner.
            weight = 1.0 - h / (2 * h_max)
            arrived = nxt.get((NAV, "info", "arrived"))[:, 0, 0]
            collided = nxt.get((NAV, "info", "collided"))[:, 0, 0]
            cost += going * weight * (collided * cfg.collision_cost - arrived * cfg.arrival_bonus)
            st = nxt.get("state")
            gap = torch.linalg.vector_norm(st["pose"][:, 1:, :2] - st["pose"][:, :1, :2], dim=-1) - reach
            gap = gap.masked_fill(~st["active"][:, 1:], torch.inf).amin(-1)
            cost += going * cfg.clearance_weight * (cfg.margin - gap).clamp(0.0, cfg.margin) * self.env.dt
            end = torch.where(going, nxt.get((NAV, "observation", "goal_polar"))[:, 0, 0], end)
            ended = ended | nxt.get("done").reshape(r)
            if bool(ended.all()):
                break
            out = nxt
        cost = cost - cfg.progress_weight * (start - end)
        per_sample = cost.reshape(-1, c, s)
        score = per_sample.amax(-1) if cfg.risk == "worst" else per_sample.mean(-1)
        best = score.argmin(-1)  # [P]
        return first.reshape(-1, c, s, 2)[torch.arange(best.numel(), device=best.device), best, 0]

    @torch.no_grad()
    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td -> td with the planned ``("navigator", "action")``; episodes already done get 0."""
        if self.game is None or self.adversary is None:
            raise RuntimeError(
                "the clairvoyant planner plays the cell's own adversaries ahead: bind(game, adversary)"
                " first (navrl-eval and navrl-study cells do; training and best-response runs cannot)"
            )
        state = td.get("state")
        b = state.batch_size[0]
        if state["pose"].shape[1] == 1 or td.get((NAV, "observation", "velocity")).shape[-2] != 1:
            raise ValueError(ONE_PROTAGONIST)
        done = td.get("done", None)
        live = torch.ones(b, dtype=torch.bool, device=state.device) if done is None else ~done.reshape(b)
        action = torch.zeros(b, 1, 2, device=state.device, dtype=state["pose"].dtype)
        rows = live.nonzero().squeeze(-1)
        n = rows.numel()
        if n:
            # Padded to a power of two (the first row repeated): a handful of env sizes per cell.
            padded = min(1 << (n - 1).bit_length(), max(b, n))
            episodes = torch.cat((rows, rows[:1].expand(padded - n)))
            action[rows, 0] = self._plan(td, episodes)[:n].to(action.dtype)
        td.set((NAV, "action"), action)
        return td


def clairvoyant_controller(env: EnvConfig, cfg: ClairvoyantConfig) -> ClairvoyantPlanner:
    """The planner as a controller (see :class:`ClairvoyantPlanner`), to :meth:`~ClairvoyantPlanner.bind`."""
    return ClairvoyantPlanner(env, cfg)

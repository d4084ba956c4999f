"""One scenario x controller cell: all its episodes in ONE batched env, stepped until every robot
has an outcome or the time limit (no Python loop over episodes or agents)."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import torch
from tensordict.nn import TensorDictModuleBase

from navrl.config.eval_schema import EvalConfig
from navrl.config.schema import GameConfig
from navrl.evaluation.controllers import PerAgent, adversary_neighbors, build_adversary, build_controller
from navrl.evaluation.scenarios import TEST, EvalScenario, check_placement, with_adversaries, with_tau
from navrl.game import NavigationGame
from navrl.game.env import jittered_starts
from navrl.game.outcomes import EpisodeRecords, EpisodeTracker

NAV, ADV = "navigator", "adversary"


@dataclass
class CellResult:
    """Records of one cell, the poses of its first ``keep_rows`` rows, and its cost."""

    scenario: str
    controller: str
    episodes: int
    records: EpisodeRecords
    # pose [T+1, keep, N, 3], half_size [keep, N], goal [keep, K, 2], steps [keep, K] (per-robot
    # steps until its outcome), outcome [keep, K]; scalars n_navigators, dt.
    trajectory: dict[str, np.ndarray] | None
    steps: int
    wall_s: float


def cell_game_config(scenario: EvalScenario, cfg: EvalConfig) -> GameConfig:
    """The GameConfig of a cell: eval env with the time limit, the scenario at ``cfg.tau`` with
    ``cfg.n_adversaries`` adversaries; a learned adversary policy observes as many neighbours as
    it was trained with, whatever the crowd's size (``env.adversary_neighbors``)."""
    scenario = with_adversaries(scenario, cfg.n_adversaries)
    env = dataclasses.replace(cfg.env, max_steps=cfg.max_steps)
    if env.adversary_neighbors is None and "policy" in scenario.adversary_drivers:
        env = dataclasses.replace(env, adversary_neighbors=adversary_neighbors(cfg.adversary_policy))
    return GameConfig(
        env=env, scenario=with_tau(scenario, cfg.tau), num_envs=cfg.episodes, device=cfg.device, seed=cfg.seed
    )


def _navigator_driver(scenario: EvalScenario, name: str, game: GameConfig, cfg: EvalConfig):
    def one(driver: str) -> TensorDictModuleBase:
        options = cfg.controller_options.get(driver, {})
        return build_controller(driver, game, options, cfg.navigator_deterministic)

    names = [name if d == TEST else d for d in scenario.navigator_drivers]
    distinct = list(dict.fromkeys(names))
    if len(distinct) == 1:
        return one(distinct[0])
    return PerAgent(NAV, [one(d) for d in distinct], [distinct.index(d) for d in names])


def _adversary_driver(scenario: EvalScenario, game: GameConfig, cfg: EvalConfig):
    if not scenario.n_adversaries:
        return None
    names = [cfg.adversary_policy if d == "policy" else d for d in scenario.adversary_drivers]
    distinct = list(dict.fromkeys(names))
    drivers = [build_adversary(d, game, cfg.adversary_deterministic) for d in distinct]
    if len(distinct) == 1:
        return drivers[0]
    return PerAgent(ADV, drivers, [distinct.index(d) for d in names])


@torch.no_grad()
def run_cell(scenario: EvalScenario, controller: str, cfg: EvalConfig) -> CellResult:
    """Runs ``cfg.episodes`` seeded episodes of ``controller`` on ``scenario`` in one batched env."""
    start = time.perf_counter()
    scenario = with_adversaries(scenario, cfg.n_adversaries)
    check_placement(scenario, cfg.env, cfg.tau)
    game = cell_game_config(scenario, cfg)
    env = NavigationGame(game)
    navigator = _navigator_driver(scenario, controller, game, cfg)
    adversary = _adversary_driver(scenario, game, cfg)
    if hasattr(navigator, "bind"):  # a planner over the cell's own game (CELL_ONLY controllers)
        navigator.bind(game, adversary)
    b, k, keep = cfg.episodes, env.n_navigators, cfg.keep_rows
    # Sampled actions (adversary policies) draw from torch's RNG: seed it for this cell only.
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        td = env.reset(scenario.reset_td(b, env.device))
        if cfg.start_jitter > 0:
            td = env.reset(jittered_starts(td, cfg.start_jitter, cfg.seed))
        state = td["state"]
        tracker = EpisodeTracker(state["pose"], state["goal"], state["half_size"], env.cfg.env.dt, k)
        poses = [state["pose"][:keep].cpu()] if keep else []
        half0, goal0 = state["half_size"][:keep].cpu(), state["goal"][:keep].cpu()
        steps = 0
        for _ in range(cfg.max_steps):
            td = navigator(td)
            if adversary is not None:
                td = adversary(td)
            nxt = env.step(td)["next"]
            s = nxt["state"]
            tracker.update(
                s["pose"],
                nxt[NAV, "info", "arrived"].squeeze(-1),
                nxt[NAV, "info", "collided"].squeeze(-1),
                nxt["done"].squeeze(-1),
                nxt["truncated"].squeeze(-1),
                s["active"],
                s["half_size"],
            )
            steps += 1
            if keep:
                poses.append(s["pose"][:keep].cpu())
            if bool(tracker.finished.all()):
                break
            td = nxt
    trajectory = None
    if keep:
        trajectory = {
            "pose": torch.stack(poses).numpy(),
            "half_size": half0.numpy(),
            "goal": goal0.numpy(),
            "steps": tracker.steps[:keep].cpu().numpy(),
            "outcome": tracker.outcome[:keep].cpu().numpy(),
            "n_navigators": np.array(k),
            "dt": np.array(env.cfg.env.dt),
        }
    return CellResult(
        scenario=scenario.name,
        controller=controller,
        episodes=b,
        records=tracker.records(scenario.tested()),
        trajectory=trajectory,
        steps=steps,
        wall_s=time.perf_counter() - start,
    )

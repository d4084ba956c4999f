"""Quick evaluation during and after training: one seeded episode per env row, batched."""

from __future__ import annotations

import dataclasses

import torch
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from navrl.config.schema import PARADIGMS, GameConfig
from navrl.game import NavigationGame
from navrl.game.env import jittered_starts
from navrl.game.outcomes import ABORTED, COLLISION, RUNNING, SUCCESS, TIMEOUT, EpisodeTracker


@torch.no_grad()
def run_episodes(
    game: GameConfig,
    navigator: TensorDictModuleBase,
    adversary: TensorDictModuleBase | None,
    tau: float,
    num_envs: int,
    seed: int,
    start_jitter: float = 0.0,
) -> tuple[torch.Tensor, NavigationGame, EpisodeTracker]:
    """One seeded episode per row of ``num_envs`` rows: the outcome code of every robot ``[B, K]``
    (navrl/game/outcomes.py; robots still driving at the time limit count as TIMEOUT), the env and
    the tracker that counted them (travel times, paths).
    ``start_jitter`` (m): seeded uniform noise on every start (see :func:`jittered_starts`)."""
    scenario = dataclasses.replace(game.scenario, tau=float(tau))
    # Training's per-row draws (scripted or pooled opponents, tau rehearsal) stay out: every row
    # plays ``adversary`` at ``tau`` itself.
    opponents = dataclasses.replace(
        game.env.opponents, scripted_fraction=0.0, tau_rehearsal=0.0, pool_fraction=0.0
    )
    env_cfg = dataclasses.replace(game.env, opponents=opponents)
    cfg = dataclasses.replace(game, env=env_cfg, scenario=scenario, num_envs=num_envs, seed=seed)
    env = NavigationGame(cfg)
    td = env.reset()
    if start_jitter > 0:
        td = env.reset(jittered_starts(td, start_jitter, seed))
    state = td["state"]
    # The same outcome bookkeeping as navrl-eval (navrl/game/outcomes.py): a robot's outcome is
    # its first event; a robot still driving when its row ends has timed out or been aborted.
    tracker = EpisodeTracker(state["pose"], state["goal"], state["half_size"], cfg.env.dt, env.n_navigators)
    for _ in range(cfg.env.max_steps):
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            td = navigator(td)
        if adversary is not None:
            with set_exploration_type(ExplorationType.RANDOM):
                td = adversary(td)
        stepped = env.step(td)
        nxt = stepped["next"]
        tracker.update(
            nxt["state", "pose"],
            nxt["navigator", "info", "arrived"].squeeze(-1),
            nxt["navigator", "info", "collided"].squeeze(-1),
            nxt["done"].squeeze(-1),
            nxt["truncated"].squeeze(-1),
            nxt["state", "active"],
            nxt["state", "half_size"],
        )
        if bool(tracker.finished.all()):
            break
        td = step_mdp(stepped)
    # Robots still running when the loop stops (the time limit) count as timeouts, as in navrl-eval.
    return tracker.outcome.masked_fill(tracker.outcome == RUNNING, TIMEOUT), env, tracker


def evaluate_policy(
    game: GameConfig,
    navigator: TensorDictModuleBase,
    adversary: TensorDictModuleBase | None,
    tau: float = 1.0,
    episodes_per_paradigm: int = 200,
    seed: int = 12345,
) -> dict[str, float]:
    """Success / collision / timeout rates of ``navigator`` (deterministic) against ``adversary``
    (sampled) at ``tau``, ``episodes_per_paradigm`` episodes for each paradigm of the scenario."""
    n_paradigms = len(game.scenario.paradigms) if game.scenario.layout == "adversarial" else 1
    outcome, env, _ = run_episodes(game, navigator, adversary, tau, episodes_per_paradigm * n_paradigms, seed)
    rate = {code: (outcome == code).float() for code in (SUCCESS, COLLISION, TIMEOUT, ABORTED)}
    out = {
        "success_rate": float(rate[SUCCESS].mean()),
        "collision_rate": float(rate[COLLISION].mean()),
        "timeout_rate": float(rate[TIMEOUT].mean()),
        # Rows ended by something other than the robot's own outcome or the time limit.
        "aborted_rate": float(rate[ABORTED].mean()),
    }
    if game.scenario.layout == "adversarial":
        paradigm = env.paradigm
        for name in game.scenario.paradigms:
            sel = paradigm == PARADIGMS.index(name)
            out[f"{name}/success_rate"] = float(rate[SUCCESS][sel].mean())
    return out

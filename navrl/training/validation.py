"""Checkpoint selection during training: score the navigator on a held-out validation slice.

The slice is what the robustness suite asks of a protagonist, on its own seeds: scripted
adversaries it may never have trained against (exact positions, at tau = 1 sizes, a fixed speed)
in each paradigm of the run's scenario, and multi-robot scenes in which every robot runs the
navigator (where a policy trained only against adversaries can lose its manners). The score is
the mean success over the slice's entries; the trainer keeps the best-scoring iteration (the
latest of equal scores) as ``checkpoints/best.pt`` (and ``best_policy.pt``) beside ``last.pt``.

The validation never touches the training RNG (it runs under ``torch.random.fork_rng``), so a run
with validation trains exactly the weights of the same run without it.
"""

from __future__ import annotations

import dataclasses
import math

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from navrl.config.schema import ConfigError, GameConfig, ScenarioConfig, fail, steps_in, validate
from navrl.config.train_schema import ValidationConfig
from navrl.game import NavigationGame
from navrl.game.outcomes import SUCCESS
from navrl.game.scripted import ADV, STATE_KEYS, ScriptedAdversary, pick_per_row
from navrl.sim.layouts import LayoutError
from navrl.training.evaluate import run_episodes

# Robots per multi-robot scene (swap6 is fixed at 6 by its layout).
SCENE_NAVIGATORS = {"swap6": 6}


def placed_scene(game: GameConfig, key: str, device: str | torch.device | None = None) -> NavigationGame:
    """One row of a multi-robot scene, validated, built and placed (the probe env, for its specs).
    A scene the arena cannot hold raises ConfigError naming ``key`` with the scene's robot count."""
    try:
        probe = NavigationGame(dataclasses.replace(validate(game), num_envs=1), device=device)
        probe.reset()
    except (ConfigError, LayoutError) as err:
        fail(key, game.scenario.n_navigators, f"a {game.scenario.layout} scene the arena holds ({err})")
    return probe


class Validator:
    """Scores a navigator on the validation slice of ``cfg`` (see the module docstring)."""

    def __init__(self, cfg: ValidationConfig, game: GameConfig) -> None:
        self.cfg = cfg
        # Small batches, built afresh each time: compiling them would cost more than it saves.
        env = dataclasses.replace(game.env, max_steps=steps_in(cfg.time_limit, game.env.dt), compile=False)
        self.game = dataclasses.replace(game, env=env, seed=cfg.seed)
        agg = env.aggressiveness
        speed = agg.max_speed if cfg.max_speed is None else [agg.max_speed[0], float(cfg.max_speed)]
        self.scripted_game = dataclasses.replace(
            self.game,
            env=dataclasses.replace(env, aggressiveness=dataclasses.replace(agg, max_speed=speed)),
        )
        # Built and placed once (one probe row): a scene the arena cannot hold fails at start-up.
        scene_env = dataclasses.replace(env, max_steps=steps_in(cfg.scene_time_limit, game.env.dt))
        self.scenes: dict[str, GameConfig] = {}
        for layout in cfg.scenes:
            n = SCENE_NAVIGATORS.get(layout, cfg.scene_navigators)
            scenario = ScenarioConfig(name=layout, layout=layout, n_navigators=n, n_adversaries=0)
            scene = dataclasses.replace(self.game, env=scene_env, scenario=scenario)
            placed_scene(scene, "validation.scene_navigators")  # validates it too
            self.scenes[layout] = scene

    @torch.no_grad()
    def __call__(
        self, navigator: TensorDictModuleBase, adversary: TensorDictModuleBase | None
    ) -> dict[str, float]:
        """``{"validation/<entry>/success_rate": ..., "validation/score": mean}`` (rates in [0, 1]),
        and each scene's ``"validation/<layout>/extra_time"`` (s, mean over the robots that arrived)."""
        cfg, out = self.cfg, {}
        opponents = [o for o in cfg.opponents if o != "learned" or adversary is not None]
        with torch.random.fork_rng(devices=[]):
            if opponents:
                # Every opponent in one batch: row r plays paradigm r % P against opponent (r // P) % O.
                n_paradigms = len(self.game.scenario.paradigms)
                rows = cfg.episodes * n_paradigms * len(opponents)
                index = (torch.arange(rows) // n_paradigms) % len(opponents)
                driver = RowOpponents(self.scripted_game, opponents, index, adversary)
                outcome, _, _ = run_episodes(self.scripted_game, navigator, driver, 1.0, rows, cfg.seed)
                success = (outcome[:, 0] == SUCCESS).float()
                for i, name in enumerate(opponents):
                    out[f"validation/vs_{name}/success_rate"] = float(success[index == i].mean())
            for layout, game in self.scenes.items():
                outcome, _, tracker = run_episodes(
                    game, navigator, None, 1.0, cfg.scene_episodes, cfg.seed, cfg.scene_jitter
                )
                success = outcome == SUCCESS
                out[f"validation/{layout}/success_rate"] = float(success.float().mean())
                # Among the robots that arrived (navrl-eval's extra time, v_ref = the robot's v_max).
                extra = tracker.extra_time(game.env.rewards.goal_radius, game.env.limits.navigator_v_max)
                arrived = float(extra[success].mean()) if success.any() else math.nan
                out[f"validation/{layout}/extra_time"] = arrived
        rates = [v for k, v in out.items() if k.endswith("/success_rate")]
        out["validation/score"] = sum(rates) / len(rates) if rates else float("nan")
        return out


class RowOpponents(TensorDictModuleBase):
    """Drives each row's adversaries with its own opponent: ``opponents[index[row]]``, a scripted
    strategy or ``"learned"`` (``learned``, sampled). Each driver runs once on the whole batch."""

    def __init__(
        self,
        game: GameConfig,
        opponents: list[str],
        index: torch.Tensor,
        learned: TensorDictModuleBase | None = None,
    ) -> None:
        super().__init__()
        self.scripted = ScriptedAdversary(game.env, game.scenario.n_navigators)
        self.strategies = tuple(o for o in opponents if o != "learned")
        # Column of each row's opponent among [*strategies, learned].
        column = {name: i for i, name in enumerate(self.strategies)} | {"learned": len(self.strategies)}
        self.register_buffer("column", torch.tensor([column[o] for o in opponents])[index], persistent=False)
        self.learned = learned if "learned" in opponents else None
        self.in_keys = sorted({*STATE_KEYS, *(learned.in_keys if self.learned else ())}, key=str)
        self.out_keys = [(ADV, "action")]

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td -> td with ``("adversary", "action")`` [B, M, 2]."""
        every = [self.scripted.commands(td["state"], self.strategies)] if self.strategies else []
        if self.learned is not None:
            with set_exploration_type(ExplorationType.RANDOM):
                learned = self.learned(td.clone(False)).get((ADV, "action"))
            every.append(learned[..., None, :])
        every = torch.cat([e.to(every[0].dtype) for e in every], dim=-2)  # [B, M, S, 2]
        td.set((ADV, "action"), pick_per_row(every, self.column.to(every.device)))
        return td

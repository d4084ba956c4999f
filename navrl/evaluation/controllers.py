"""Every controller the evaluation runs, resolved by name: baselines from the registry, learned
policies (shipped names or ``path/to/policy.pt``), and the adversary drivers."""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase
from torch import Tensor, nn
from torchrl.envs.utils import ExplorationType, set_exploration_type

from navrl.baselines import available_controllers, make_controller, straight_to_goal_command
from navrl.config.eval_schema import SCRIPTED_ADVERSARIES
from navrl.config.schema import (
    LIDAR_NOISE_KEYS,
    LIDAR_RESULT_NEUTRAL_KEYS,
    SCRIPTED_STRATEGIES,
    ConfigError,
    EnvConfig,
    GameConfig,
    LidarConfig,
)
from navrl.game.observations import goal_polar
from navrl.game.scripted import ScriptedAdversary

NAV, ADV = "navigator", "adversary"
# The policies the docs name: a missing one is "not shipped" (with the fix), not "unknown".
DOCUMENTED_POLICIES = (
    "navrl_discrete",
    "navrl_linear",
    "navrl_sigmoid",
    "navrl_robust",
    "navrl_robust_long",
    "navrl_robust_dagger",
    "drlmaca",
)


def _shipped() -> list[str]:
    from navrl.training.pretrained import available

    return available()


def check_policy(name: str, what: str) -> None:
    """Raises ConfigError unless ``name`` is a shipped policy or an existing ``.pt`` file."""
    if name.endswith(".pt"):
        if not Path(name).is_file():
            raise ConfigError(f"{what} {name!r}: no such file")
        return
    from navrl.training.pretrained import pretrained_path

    if pretrained_path(name) is None:
        raise ConfigError(
            f"{what} {name!r}: navrl/pretrained/{name}.pt is not shipped; shipped policies:"
            f" {_shipped()}. Train and ship one (navrl.training.pretrained.ship) or give a path/to/policy.pt"
        )


def check_controller(name: str, env: EnvConfig | None = None) -> None:
    """Raises ConfigError unless ``name`` is a known baseline, a shipped policy or a policy file
    (trained with the LIDAR of ``env``, when given)."""
    if name in available_controllers():
        return
    if name in _shipped() or name in DOCUMENTED_POLICIES or name.endswith(".pt"):
        check_policy(name, "controller")
        if "navigator_actor" not in _load(name):
            raise ConfigError(
                f"controller {name!r} has no navigator actor (adversaries trained against a frozen"
                " controller, e.g. by navrl-study best_response?): use it as adversary_policy"
            )
        if env is not None:
            check_sensors(name, env)
        return
    raise ConfigError(
        f"unknown controller {name!r}; available: {available_controllers() + _shipped()}"
        " or a path/to/policy.pt"
    )


def check_adversary(name: str, env: EnvConfig | None = None) -> None:
    """Raises ConfigError unless ``name`` is a scripted driver or a policy with adversaries (whose
    trained view size matches ``env.adversary_neighbors``, when that is set)."""
    if name in SCRIPTED_ADVERSARIES:
        return
    check_policy(name, "adversary_policy")
    if "adversary_actor" not in _load(name):
        raise ConfigError(f"adversary_policy {name!r} has no adversary actor (a multi-robot policy?)")
    trained = adversary_neighbors(name)
    if env is not None and env.adversary_neighbors not in (None, trained):
        raise ConfigError(
            f"invalid config value env.adversary_neighbors={env.adversary_neighbors!r}: adversary_policy"
            f" {name!r} was trained observing {trained} other adversaries; allowed null or {trained}"
        )


@lru_cache(maxsize=16)
def _load_with_config(name: str):
    from navrl.training.pretrained import load_policy

    return load_policy(name)


def _load(name: str) -> dict[str, nn.Module]:
    return _load_with_config(name)[0]


def _layout(lidar: LidarConfig) -> LidarConfig:
    """The LIDAR settings that shape what a policy reads (beams, range, frames), noise zeroed and
    the cull left out (both ray casters read the same)."""
    neutral = {key: getattr(LidarConfig(), key) for key in LIDAR_RESULT_NEUTRAL_KEYS}
    return dataclasses.replace(lidar, **neutral, **{key: 0.0 for key in LIDAR_NOISE_KEYS})


def check_sensors(name: str, env: EnvConfig) -> None:
    """Raises ConfigError when a learned policy was trained with another LIDAR layout than ``env``
    (beams, range, frames); noise and dropped beams differ on purpose in robustness studies."""
    trained = _load_with_config(name)[1].env.lidar
    if _layout(trained) != _layout(env.lidar):
        raise ConfigError(
            f"policy {name!r} was trained with env.lidar={trained} but the evaluation env has"
            f" env.lidar={env.lidar}: set env.lidar.n_beams/max_range/n_frames to the policy's values"
        )


def fewer_frames(name: str, env: EnvConfig) -> int | None:
    """The policy's ``n_frames`` when it reads the LIDAR of ``env`` but for fewer stacked frames
    (a teacher for a student with a longer history: :class:`LatestFrames`), else None."""
    if name in available_controllers():
        return None
    trained = _load_with_config(name)[1].env.lidar
    frames = trained.n_frames
    same = _layout(dataclasses.replace(trained, n_frames=env.lidar.n_frames)) == _layout(env.lidar)
    return frames if same and frames < env.lidar.n_frames else None


class LatestFrames(TensorDictModuleBase):
    """Runs a controller trained on ``n_frames`` LIDAR frames in an env that stacks more: it reads
    only the newest ``n_frames`` of ``("navigator", "observation", "lidar")`` [B, K, F, R] (oldest
    first), so a policy can teach a student with a longer history."""

    def __init__(self, module: TensorDictModuleBase, n_frames: int) -> None:
        super().__init__()
        self.module, self.n_frames = module, n_frames
        self.in_keys, self.out_keys = list(module.in_keys), list(module.out_keys)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        key = (NAV, "observation", "lidar")
        view = td.select(*self.in_keys)
        view.set(key, td.get(key)[..., -self.n_frames :, :])
        out = self.module(view)
        for k in self.out_keys:
            td.set(k, out.get(k))
        return td


def adversary_neighbors(name: str) -> int | None:
    """How many other adversaries each adversary of policy ``name`` was trained to observe
    (``env.adversary_neighbors`` of its training env); None for the scripted drivers."""
    if name in SCRIPTED_ADVERSARIES:
        return None
    trained = _load_with_config(name)[1]
    if trained.env.adversary_neighbors is not None:
        return trained.env.adversary_neighbors
    return max(trained.scenario.n_adversaries - 1, 0)


class WithExploration(TensorDictModuleBase):
    """Runs a probabilistic actor deterministically (its mean) or sampled."""

    def __init__(self, module: TensorDictModuleBase, deterministic: bool) -> None:
        super().__init__()
        self.module, self.deterministic = module, deterministic
        self.in_keys, self.out_keys = list(module.in_keys), list(module.out_keys)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td -> td with the module's actions."""
        kind = ExplorationType.DETERMINISTIC if self.deterministic else ExplorationType.RANDOM
        with set_exploration_type(kind):
            return self.module(td)


def build_controller(
    name: str, game: GameConfig, options: dict[str, Any] | None = None, deterministic: bool = True
) -> TensorDictModuleBase:
    """A controller writing ``("navigator", "action")`` [B, K, 2] (names as in :func:`check_controller`)."""
    if name in available_controllers():
        controller = make_controller(name, game, **dict(options or {}))
        guide = getattr(getattr(controller, "cfg", None), "guide", None)
        if guide is not None:  # a planner filtering a policy's commands (lidar_planner guide=...)
            check_controller(guide, game.env)
            controller.bind_guide(WithExploration(_load(guide)["navigator_actor"], True))
        return controller
    return WithExploration(_load(name)["navigator_actor"], deterministic)


class _Still(nn.Module):
    def forward(self, velocity: Tensor) -> Tensor:
        return torch.zeros_like(velocity)


class _Chase(nn.Module):
    """Each adversary turns towards the protagonist (agent 0) and drives at ``v_max``."""

    def __init__(self, k: int, v_max: float, omega_max: float) -> None:
        super().__init__()
        self.k, self.v_max, self.omega_max = k, v_max, omega_max

    def forward(self, pose: Tensor) -> Tensor:
        target = pose[:, :1, :2].expand(-1, pose.shape[1] - self.k, -1)
        polar = goal_polar(pose[:, self.k :], target)
        return straight_to_goal_command(polar, self.v_max, self.omega_max)


def build_adversary(name: str, game: GameConfig, deterministic: bool = False) -> TensorDictModuleBase:
    """A driver writing ``("adversary", "action")`` [B, M, 2]: ``still``, ``straight``, a scripted
    strategy (``pursuit``, ``lead``, ``blocker``, ``walker``) or a policy."""
    if name == "still":
        return TensorDictModule(
            _Still(), in_keys=[(ADV, "observation", "velocity")], out_keys=[(ADV, "action")]
        )
    if name == "straight":
        env = game.env
        chase = _Chase(1, max(env.aggressiveness.max_speed), env.limits.adversary_omega_max)
        return TensorDictModule(chase, in_keys=[("state", "pose")], out_keys=[(ADV, "action")])
    if name in SCRIPTED_STRATEGIES:
        return ScriptedAdversary(game.env, 1, name)
    return WithExploration(_load(name)["adversary_actor"], deterministic)


class PerAgent(TensorDictModuleBase):
    """Runs several drivers of one group and keeps, per agent, the action of its own driver.

    ``drivers``: modules writing ``(group, "action")`` [B, A, 2]; ``assignment [A]`` (int) picks one
    per agent. One call per distinct driver, never per agent.
    """

    def __init__(self, group: str, drivers: list[TensorDictModuleBase], assignment: list[int]) -> None:
        super().__init__()
        self.group = group
        self.drivers = nn.ModuleList(drivers)
        self.register_buffer("assignment", torch.tensor(assignment, dtype=torch.int64), persistent=False)
        self.in_keys = sorted({k for d in drivers for k in d.in_keys}, key=str)
        self.out_keys = [(group, "action")]

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td -> td with ``(group, "action")`` mixed per agent."""
        key = (self.group, "action")
        actions = torch.stack([d(td.clone(False)).get(key) for d in self.drivers])  # [D, B, A, 2]
        pick = self.assignment.to(actions.device)[None, None, :, None].expand(1, *actions.shape[1:])
        td.set(key, actions.gather(0, pick).squeeze(0))
        return td

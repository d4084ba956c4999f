"""The LIDAR planner as a run-time guard on a deployed policy (``deploy.guard``).

The exported policy proposes a command; :class:`~navrl.baselines.lidar_planner.LidarPlanner`,
reading the same three inputs, keeps it or replaces it by the rule of its preset (``lidar_guard``:
only by a command no prediction sees collide; docs/evaluation.md). Everything runs in the
policy's units (its action box and ``dt``, its LIDAR layout from the metadata): the planner
predicts people from the displacement between stacked frames, which are the training ``dt``
apart in policy time, so its speeds are the policy's too.
"""

from __future__ import annotations

from typing import Any

import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import Tensor

from navrl.baselines import make_controller
from navrl.baselines.lidar_planner import LidarPlanner
from navrl.config import ConfigError
from navrl.config.schema import EnvConfig
from navrl.deploy.policy import PolicyMeta

NAV = "navigator"


def guard_env(meta: PolicyMeta) -> EnvConfig:
    """The world a guard plans in: the policy's LIDAR layout, command box and ``dt`` (the other
    constants, e.g. the robot's footprint, are the training defaults)."""
    env = EnvConfig()
    env.dt = meta.dt
    env.lidar.n_beams, env.lidar.n_frames, env.lidar.max_range = meta.n_beams, meta.n_frames, meta.max_range
    lim = env.limits
    lim.navigator_v_min, lim.navigator_v_max = meta.action_low[0], meta.action_high[0]
    lim.navigator_omega_max = max(abs(meta.action_low[1]), abs(meta.action_high[1]))
    return env


class ScanGuard:
    """``(lidar [1, F, R], goal_polar [1, 2], velocity [1, 2], proposal [1, 2]) -> action [1, 2]``
    (policy units): a planner preset (``lidar_guard`` or ``lidar_planner``) guiding on the proposal."""

    def __init__(self, meta: PolicyMeta, name: str, options: dict[str, Any] | None = None) -> None:
        options = dict(options or {})
        if "guide" in options:
            raise ConfigError("deploy.guard_options.guide: not allowed (the deployed policy is the guide)")
        try:
            planner = make_controller(name, guard_env(meta), **options)
        except ConfigError as err:
            raise ConfigError(f"deploy.guard_options: {err}") from err
        if not isinstance(planner, LidarPlanner):
            raise ConfigError(f"deploy.guard: {name!r} is not a LIDAR planner preset (lidar_guard, ...)")
        self.planner = planner
        self._proposal = torch.zeros(1, 1, 2)
        # The guide writes the command the policy proposed for this very observation.
        planner.bind_guide(
            TensorDictModule(
                lambda velocity: self._proposal.expand_as(velocity).clone(),
                in_keys=[(NAV, "observation", "velocity")],
                out_keys=[(NAV, "action")],
            )
        )

    def __call__(self, lidar: Tensor, goal_polar: Tensor, velocity: Tensor, proposal: Tensor) -> Tensor:
        """The guarded command ``[1, 2]`` for one robot (the proposal, or the planner's override)."""
        self._proposal = proposal.reshape(1, 1, 2).to(torch.float32)
        obs = {"lidar": lidar[:, None], "goal_polar": goal_polar[:, None], "velocity": velocity[:, None]}
        td = TensorDict({NAV: {"observation": obs}}, batch_size=[1])
        return self.planner(td)[NAV, "action"].reshape(1, 2)

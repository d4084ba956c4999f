"""Every baseline runs in the multi-robot and the adversarial scenarios and obeys the limits."""

from __future__ import annotations

import pytest
import torch

from navrl.baselines import CELL_ONLY, available_controllers, make_controller
from navrl.evaluation.controllers import build_adversary
from navrl.sim import wrap_angle
from tests.conftest import make_env


@pytest.mark.parametrize("scenario", ["swap6", "chasing"])
@pytest.mark.parametrize("name", available_controllers())
def test_controller_writes_actions_within_limits(name, scenario):
    if (name.startswith("oracle") or name in CELL_ONLY) and scenario == "swap6":
        pytest.skip("the oracles plan against adversaries (tests/baselines/test_oracle.py)")
    env = make_env(scenario, num_envs=3)
    lim = env.cfg.env.limits
    ctrl = make_controller(name, env.cfg)
    if name in CELL_ONLY:  # its model of the adversaries: standing still, as they do below
        ctrl.bind(env.cfg, build_adversary("still", env.cfg))
    td = env.reset()
    start = td["state", "pose"][:, : env.n_navigators].clone()
    for _ in range(15):
        td = ctrl(td)
        action = td["navigator", "action"]
        assert action.shape == (3, env.n_navigators, 2)
        assert torch.isfinite(action).all()
        assert action[..., 0].min() >= lim.navigator_v_min and action[..., 0].max() <= lim.navigator_v_max
        assert action[..., 1].abs().max() <= lim.navigator_omega_max
        if env.n_adversaries:
            td["adversary", "action"] = torch.zeros(3, env.n_adversaries, 2)
        td = env.step(td)["next"]
    end = td["state", "pose"][:, : env.n_navigators]
    moved = torch.linalg.vector_norm(end[..., :2] - start[..., :2], dim=-1)
    turned = wrap_angle(end[..., 2] - start[..., 2]).abs()
    assert ((moved > 0.3) | (turned > 0.5)).all()  # 1.5 s in: on its way, or turning to face the goal

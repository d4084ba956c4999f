"""The privileged planner (the suite's ceiling row) dodges what a straight-to-goal robot hits."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.baselines import controller_config, make_controller
from navrl.config import ConfigError
from navrl.game.scripted import ScriptedAdversary
from tests.conftest import make_env, place


def _head_on(controller: str, steps: int = 40) -> bool:
    """True if the robot collides within ``steps`` with one interceptor crossing its path at 1 m/s."""
    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 1, "scenario.tau": 1.0})
    env.cfg.env.aggressiveness.max_speed = [0.0, 1.0]
    td = place(env, [[0.0, 0.0, 0.0], [3.0, 2.0, -math.pi / 2]], [[6.0, 0.0]])
    navigator = make_controller(controller, env.cfg)
    adversary = ScriptedAdversary(env.cfg.env, 1, "lead")
    for _ in range(steps):
        td = adversary(navigator(td))
        nxt = env.step(td)["next"]
        if bool(nxt["navigator", "info", "collided"].any()):
            return True
        if bool(nxt["done"].any()):
            return False
        td = nxt
    return False


def test_straight_is_hit_and_the_oracle_dodges():
    assert _head_on("straight")
    assert not _head_on("oracle")
    assert not _head_on("oracle_lidar_range")  # the interceptor starts 3.3 m away: within range


def test_the_lidar_range_oracle_plans_only_against_adversaries_within_range(monkeypatch):
    from navrl.baselines.oracle import OraclePlanner

    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 2, "scenario.tau": 0.0})
    # Squares of half size 0.05 (tau 0): corners 2.93 m and 4.93 m away; the range is 3.5 m.
    td = place(env, [[0.0, 0.0, 0.0], [3.0, 0.0, math.pi], [-5.0, 0.0, 0.0]], [[6.0, 0.0]])
    seen = {}
    cost = OraclePlanner._cost

    def spy(self, model, pose, velocity, goal, half, tau, present):
        seen[self.cfg.sensing] = present.clone()
        return cost(self, model, pose, velocity, goal, half, tau, present)

    monkeypatch.setattr(OraclePlanner, "_cost", spy)
    make_controller("oracle", env.cfg)(td.clone())
    make_controller("oracle_lidar_range", env.cfg)(td.clone())
    assert seen["full"].tolist() == [[True, True, True]]
    assert seen["lidar_range"].tolist() == [[True, True, False]]


def test_oracle_options_are_validated():
    assert controller_config("oracle", horizon_steps=4).horizon_steps == 4
    with pytest.raises(ConfigError, match=r"controller\.models"):
        controller_config("oracle", models=["telepathy"])
    with pytest.raises(ConfigError, match=r"controller\.n_speeds"):
        controller_config("oracle", n_speeds=0)
    with pytest.raises(ConfigError, match=r"controller\.sensing='xray'.*lidar_range"):
        controller_config("oracle", sensing="xray")


def test_oracle_refuses_rows_without_adversaries():
    env = make_env("swap6", num_envs=1)
    with pytest.raises(ValueError, match="adversarial"):
        make_controller("oracle", env.cfg)(env.reset())
    assert torch.is_tensor(env.reset()["state", "pose"])


def test_rollout_costs_follow_a_command_schedule():
    # Nobody near, the goal 5 m ahead: 1 m/s for 3 of 8 steps of 0.2 s, then standing, makes
    # 0.6 m of progress (cost -0.6); a schedule that holds one command costs what holding it does.
    from navrl.baselines.oracle import rollout_costs

    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 1})
    cfg = controller_config("oracle", horizon_steps=8, prediction_dt=0.2)
    pose = torch.tensor([[[0.0, 0.0, 0.0], [9.0, 9.0, 0.0]]])
    args = (torch.zeros(1, 2, 2), torch.tensor([[[5.0, 0.0]]]), torch.full((1, 2), 0.1))
    present = torch.tensor([[True, False]])
    scripted = ScriptedAdversary(env.cfg.env)

    def cost(candidates: torch.Tensor) -> torch.Tensor:
        return rollout_costs(
            cfg, candidates, scripted, "pursuit", pose, *args, present, v_max=torch.ones(1, 1)
        )

    go, stand = torch.tensor([1.0, 0.0]), torch.zeros(2)
    schedule = torch.stack([go] * 3 + [stand] * 5)[None, None]  # [1, 1, 8, 2]
    torch.testing.assert_close(cost(schedule), torch.tensor([[-0.6]]))
    held = torch.stack((go, torch.tensor([0.5, 1.0])))  # [2, 2]
    torch.testing.assert_close(cost(held[None, :, None].expand(1, 2, 8, 2)), cost(held))


def test_static_gaps_follow_the_robot_along_its_path():
    # A wall point 1 m ahead; driving at 1 m/s for 0.2 s steps closes the gap by 0.2 m a step
    # (less the robot square's corner reach, half size x 1.42); turning in place keeps it.
    from navrl.baselines.oracle import static_gaps

    cfg = controller_config("oracle", horizon_steps=3, prediction_dt=0.2)
    pose, half = torch.zeros(1, 2, 3), torch.full((1, 2), 0.1)
    static, present = torch.tensor([[[1.0, 0.0], [0.0, 5.0]]]), torch.tensor([[True, False]])
    gaps = static_gaps(cfg, torch.tensor([[1.0, 0.0], [0.0, 1.0]]), pose, half, static, present)
    reach = 0.1 * 1.42
    expected = torch.tensor([[0.8, 0.6, 0.4], [1.0, 1.0, 1.0]]) - reach
    torch.testing.assert_close(gaps, expected)

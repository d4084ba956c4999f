"""The rollout planner over the game itself (the tightest ceiling row) and the env's load_state."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.baselines import controller_config, make_controller
from navrl.config import ConfigError
from navrl.config.eval_schema import EvalConfig
from navrl.evaluation.runner import run_cell
from navrl.evaluation.scenarios import load_scenario
from navrl.game.scripted import ScriptedAdversary
from tests.conftest import make_env, place


def _interceptor_env():
    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 1, "scenario.tau": 1.0})
    env.cfg.env.aggressiveness.max_speed = [0.0, 1.0]
    return env


def _collides(controller: str, steps: int = 150) -> tuple[bool, bool]:
    """(collided, arrived) of the robot against one interceptor crossing its path at 1 m/s (the
    planner escapes it by a loop and arrives after ~10 s)."""
    env = _interceptor_env()
    td = place(env, [[0.0, 0.0, 0.0], [3.0, 2.0, -math.pi / 2]], [[4.0, 0.0]])
    navigator = make_controller(controller, env.cfg)
    adversary = ScriptedAdversary(env.cfg.env, 1, "lead")
    if hasattr(navigator, "bind"):
        navigator.bind(env.cfg, adversary)
    for _ in range(steps):
        td = adversary(navigator(td))
        nxt = env.step(td)["next"]
        if bool(nxt["done"].any()):
            info = nxt["navigator", "info"]
            return bool(info["collided"].any()), bool(info["arrived"].any())
        td = nxt
    return False, False


def test_straight_is_intercepted_and_the_clairvoyant_planner_arrives():
    assert _collides("straight") == (True, False)
    assert _collides("clairvoyant") == (False, True)


def test_load_state_branches_an_episode_exactly():
    """A second env loaded with the first's state mid-episode steps on identically (scripted
    adversaries read the exact state; the robot's commands are the same)."""
    kw = {"scenario.n_adversaries": 2, "scenario.tau": 1.0}
    a = make_env("chasing", num_envs=4, seed=1, **kw)
    b = make_env("chasing", num_envs=4, seed=2, **kw)
    pursuit = ScriptedAdversary(a.cfg.env, 1, "pursuit")
    gen = torch.Generator().manual_seed(0)
    commands = torch.rand(10, 4, 1, 2, generator=gen) * torch.tensor([1.0, 2.0]) - torch.tensor([0.0, 1.0])
    td = a.reset()
    for t in range(4):
        td["navigator", "action"] = commands[t]
        td = a.step(pursuit(td))["next"]
    state = td["state"].clone()
    state["active"][1, 2] = False  # a removed adversary stays removed
    a.load_state(state)  # the same state, now with the removal, in both
    tb = b.load_state(state)
    assert torch.equal(tb["state", "velocity"], state["velocity"])
    assert tb["state", "active"][1].tolist() == [True, True, False]
    assert torch.allclose(
        tb["navigator", "observation", "goal_polar"], td["navigator", "observation", "goal_polar"]
    )
    ta = tb.clone()
    for t in range(4, 10):
        ta["navigator", "action"] = tb["navigator", "action"] = commands[t]
        ta, tb = a.step(pursuit(ta))["next"], b.step(pursuit(tb))["next"]
        assert torch.allclose(ta["state", "pose"], tb["state", "pose"], atol=1e-6)
    assert not torch.equal(ta["state", "pose"], state["pose"])  # they did move


def test_load_state_names_a_missing_or_misshaped_entry():
    env = make_env("chasing", num_envs=2, **{"scenario.n_adversaries": 1})
    state = env.reset()["state"].clone()
    with pytest.raises(ValueError, match=r"\('state', 'velocity'\) must have shape \[2, 2, 2\]"):
        env.load_state(state.clone().set("velocity", torch.zeros(2, 3, 2)))
    del state["active"]
    with pytest.raises(ValueError, match=r"needs \('state', 'active'\)"):
        env.load_state(state)


def test_the_planner_needs_a_cell_and_adversaries():
    env = _interceptor_env()
    td = env.reset()
    planner = make_controller("clairvoyant", env.cfg)
    with pytest.raises(RuntimeError, match="bind"):
        planner(td)
    swap = make_env("swap6", num_envs=1)
    with pytest.raises(ValueError, match="adversarial"):
        planner.bind(swap.cfg, None)


def test_clairvoyant_options_are_validated():
    assert controller_config("clairvoyant", samples=3).samples == 3
    with pytest.raises(ConfigError, match=r"controller\.commit_steps.*horizon_steps=24"):
        controller_config("clairvoyant", commit_steps=[30])
    with pytest.raises(ConfigError, match=r"controller\.samples"):
        controller_config("clairvoyant", samples=0)
    with pytest.raises(ConfigError, match=r"controller\.risk='median'.*mean.*worst"):
        controller_config("clairvoyant", risk="median")


def test_an_eval_cell_binds_the_planner_to_its_adversaries():
    options = {"clairvoyant": {"horizon_steps": 4, "commit_steps": [2]}}
    cfg = EvalConfig(episodes=2, tau=1.0, adversary_policy="lead", time_limit=0.5, controller_options=options)
    cfg.controllers = ["clairvoyant"]
    result = run_cell(load_scenario("chasing"), "clairvoyant", cfg)
    assert result.episodes == 2 and result.steps >= 1

"""The in-training evaluation counts each robot's own outcome."""

from __future__ import annotations

import pytest
import torch
from tensordict.nn import TensorDictModule

from navrl.baselines import straight_controller
from navrl.config import load, to_game_config
from navrl.training.evaluate import evaluate_policy


def _game(scenario: str, *overrides: str):
    return to_game_config(load("game.yaml", [f"scenario={scenario}", "env.compile=false", *overrides]))


def test_head_on_pair_driving_straight_collides_every_time():
    game = _game("circle", "scenario.n_navigators=2")
    out = evaluate_policy(game, straight_controller(), None, episodes_per_paradigm=8)
    assert out["collision_rate"] == 1.0 and out["success_rate"] == 0.0


def test_multi_robot_success_is_per_robot_and_rates_add_up():
    game = _game("random", "scenario.n_navigators=3", "env.max_steps=150")
    out = evaluate_policy(game, straight_controller(), None, episodes_per_paradigm=16)
    assert out["success_rate"] > 0.5  # straight to the goal mostly works in a sparse crowd
    total = out["success_rate"] + out["collision_rate"] + out["timeout_rate"] + out["aborted_rate"]
    assert total == pytest.approx(1.0)
    assert out["aborted_rate"] == 0.0


def _still_adversaries():
    """Adversaries that stand still: action (0, 0) for every adversary."""
    return TensorDictModule(
        lambda obs: torch.zeros(*obs.shape[:-1], 2),
        in_keys=[("adversary", "observation", "goal")],
        out_keys=[("adversary", "action")],
    )


def test_single_protagonist_outcomes_add_up():
    game = _game("chasing", "env.max_steps=100")
    out = evaluate_policy(
        game, straight_controller(), _still_adversaries(), tau=0.0, episodes_per_paradigm=16
    )
    total = out["success_rate"] + out["collision_rate"] + out["timeout_rate"] + out["aborted_rate"]
    assert total == pytest.approx(1.0) and "chasing/success_rate" in out
    # Tiny standing adversaries (tau=0): driving straight to the goal mostly gets through.
    assert out["chasing/success_rate"] == out["success_rate"] > 0.5


def test_training_draws_stay_out_of_the_evaluation():
    """Rehearsed taus and scripted or pooled rows are training's: every evaluated row plays the
    given adversary at the given tau."""
    from navrl.training.evaluate import run_episodes

    draws = ["env.opponents.tau_rehearsal=1.0", "env.opponents.scripted_fraction=0.5"]
    game = _game("mixed", "env.max_steps=5", *draws, "env.opponents.pool_fraction=0.5")
    _, env, _ = run_episodes(game, straight_controller(), _still_adversaries(), 0.9, 32, seed=1)
    assert torch.all(env._tau_active == 0.9) and torch.all(env._opponent == 0)
    assert env.cfg.env.opponents.tau_rehearsal == 0.0 and game.env.opponents.tau_rehearsal == 1.0

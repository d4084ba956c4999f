"""It learns: a few minutes of PPO measurably raise success against tau=0 adversaries."""

from __future__ import annotations

import pytest

from navrl.machine import cpu_has_native_bf16
from navrl.training import Trainer
from navrl.training.evaluate import evaluate_policy
from tests.training.conftest import tiny_config


@pytest.mark.slow
@pytest.mark.timeout(1200)
@pytest.mark.parametrize(
    "precision",
    [
        "fp32",
        # bf16 autocast learns too, where the CPU runs it natively (elsewhere it is only slow)
        pytest.param(
            "bf16", marks=pytest.mark.skipif(not cpu_has_native_bf16(), reason="no native bf16 on this CPU")
        ),
    ],
)
def test_training_raises_success_against_tau0_adversaries(tmp_path, precision):
    cfg = tiny_config(
        f"model.precision={precision}",
        "algo=ppo_tuned",
        "schedule=constant",
        "schedule.value=0.0",
        "iterations=45",
        "collector.envs_per_worker=64",
        "algo.horizon=64",
        "algo.minibatch_size=1024",
        "env.max_steps=200",
        "env.compile=true",
    )
    trainer = Trainer(cfg, tmp_path)
    game = cfg.game()
    nav, adv = trainer.modules["navigator_actor"], trainer.modules["adversary_actor"]
    before = evaluate_policy(game, nav, adv, tau=0.0, episodes_per_paradigm=100, seed=99)
    trainer.run()
    after = evaluate_policy(game, nav, adv, tau=0.0, episodes_per_paradigm=100, seed=99)
    print(f"success vs tau=0: {before['success_rate']:.2f} -> {after['success_rate']:.2f}")
    assert after["success_rate"] >= before["success_rate"] + 0.1
    first = sum(h["navigator/reward_progress"] for h in trainer.history[:5]) / 5
    last = sum(h["navigator/reward_progress"] for h in trainer.history[-5:]) / 5
    assert last > first, "the protagonist makes more progress towards its goal"

"""Self-play rows for the navigator (``scene_rows``): multi-robot envs beside the game whose
samples join the navigator's loss with a critic of their own."""

from __future__ import annotations

import pytest
import torch

from navrl.config import ConfigError
from navrl.training import Trainer
from navrl.training.checkpoint import load_checkpoint
from tests.training.conftest import tiny_config

SCENES = ["scene_rows.envs=2", "scene_rows.horizon=8", "scene_rows.navigators=3"]


def _batches(trainer):
    """One game batch and one scene batch, advantaged, as the loop hands them to the learner."""
    game, scene = trainer._collector(1), trainer._scene_batches(1)
    try:
        data, rows = next(iter(game)), next(iter(scene))
    finally:
        game.shutdown()
        scene.shutdown()
    data, rows = data.reshape(-1, data.shape[-1]), rows.reshape(-1, rows.shape[-1])
    trainer.learner.compute_advantages(data, rows)
    return data, rows


def _grads(module):
    return [p.grad.clone() if p.grad is not None else torch.zeros_like(p) for p in module.parameters()]


def test_scene_rows_are_multi_robot_self_play_inside_the_margin(tmp_path):
    trainer = Trainer(tiny_config(*SCENES, "scene_rows.wall_margin=7"), tmp_path)
    _, rows = _batches(trainer)
    assert rows.batch_size == torch.Size([2, 8])
    assert rows["navigator", "action"].shape[-2] == 3  # every robot acts, driven by the navigator
    assert "adversary" not in rows.keys()
    # Starts lie within the arena's central 20 - 2 x 7 = 6 m square.
    assert float(rows["state", "pose"][:, 0, :, :2].abs().max()) <= 3.0 + 1e-5
    assert rows["navigator", "valid"].shape == rows["next", "navigator", "reward"].shape


def test_the_scene_loss_reaches_the_actor_and_its_own_critic_scaled_by_its_weight(tmp_path):
    grads = {}
    for weight in (1.0, 0.25):
        torch.manual_seed(0)
        overrides = (*SCENES, f"scene_rows.loss_weight={weight}", "seed=3", "algo.max_grad_norm=0")
        trainer = Trainer(tiny_config(*overrides), tmp_path)  # max_grad_norm 0: no clipping
        data, rows = _batches(trainer)
        learner = trainer.learner
        nav = learner.learners["navigator"]
        nav.optimizer.step = lambda: None  # keep the weights: compare gradients only
        learner._step(nav, data.reshape(-1)[:0], rows.reshape(-1))  # scene rows alone
        grads[weight] = {
            name: _grads(trainer.modules[name])
            for name in ("navigator_actor", "navigator_critic", "navigator_scene_critic")
        }
    full, quarter = grads[1.0], grads[0.25]
    assert all(float(g.abs().sum()) == 0 for g in full["navigator_critic"])  # the game's critic: untouched
    assert any(float(g.abs().sum()) > 0 for g in full["navigator_actor"])
    assert any(float(g.abs().sum()) > 0 for g in full["navigator_scene_critic"])
    for name in ("navigator_actor", "navigator_scene_critic"):
        a = torch.cat([g.flatten() for g in full[name]])
        b = torch.cat([g.flatten() for g in quarter[name]])
        torch.testing.assert_close(b, 0.25 * a, rtol=1e-4, atol=1e-7)


def test_scene_rows_change_the_update_of_the_same_game_batch(tmp_path):
    """From the same weights, batch and minibatch order, only the scene rows make the difference;
    without them the scene critic is left alone."""
    import copy

    trainer = Trainer(tiny_config(*SCENES, "seed=5"), tmp_path)
    data, rows = _batches(trainer)
    start = copy.deepcopy(trainer._learning_state())
    actor, scene_critic = trainer.modules["navigator_actor"], trainer.modules["navigator_scene_critic"]
    after = {}
    for label, scene in (("off", None), ("on", rows)):
        trainer._restore_learning_state(copy.deepcopy(start), "start")
        stats = trainer.learner.update(data, torch.Generator().manual_seed(1), scene=scene)
        after[label] = [
            torch.cat([p.detach().flatten() for p in m.parameters()]) for m in (actor, scene_critic)
        ]
        assert ("navigator/scene/loss_objective" in stats) == (scene is not None)
    start_scene = torch.cat([v.flatten() for v in start["modules"]["navigator_scene_critic"].values()])
    assert torch.equal(after["off"][1], start_scene)
    assert not torch.allclose(after["off"][0], after["on"][0])
    assert not torch.equal(after["on"][1], start_scene)


def test_a_run_with_scene_rows_checkpoints_their_critic_and_exports_actors_only(tmp_path):
    trainer = Trainer(tiny_config(*SCENES, "eval_episodes=0"), tmp_path)
    trainer.run()
    row = trainer.history[-1]
    assert row["frames"] == 2 * (6 * 16 + 2 * 8)  # game and scene env-steps both count
    assert "scene/navigator/reward" in row and "navigator/scene_explained_variance" in row
    last = load_checkpoint(tmp_path / "checkpoints" / "last.pt")
    assert "navigator_scene_critic" in last["modules"]
    assert set(load_checkpoint(tmp_path / "policy.pt")["modules"]) == {"navigator_actor", "adversary_actor"}
    resume = f"resume={tmp_path}/checkpoints/last.pt"
    resumed = Trainer(tiny_config(*SCENES, "eval_episodes=0", "iterations=3", resume), tmp_path / "r")
    scene_critic = resumed.modules["navigator_scene_critic"].state_dict()
    for key, value in last["modules"]["navigator_scene_critic"].items():
        assert torch.equal(scene_critic[key], value)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("scene_rows.envs=-1", "scene_rows.envs"),
        ("scene_rows.layout=maze", "scene_rows.layout"),
        ("scene_rows.navigators=1", "scene_rows.navigators"),
        ("scene_rows.wall_margin=10", "scene_rows.wall_margin"),
        ("scene_rows.horizon=0", "scene_rows.horizon"),
        ("scene_rows.loss_weight=0", "scene_rows.loss_weight"),
        ("scene_rows.ring_share=2", "scene_rows.ring_share"),
        ("scene_rows.ring_share=0.5 scene_rows.ring_radius=[0.2,3]", "scene_rows.ring_radius"),
    ],
)
def test_bad_scene_rows_fail_at_start_up_naming_the_key(override, key):
    overrides = (
        override.split()
        if override.startswith("scene_rows.envs")
        else ["scene_rows.envs=2", *override.split()]
    )
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        tiny_config(*overrides)

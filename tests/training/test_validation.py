"""Checkpoint selection: the validation slice, its per-row opponents, best.pt beside last.pt."""

from __future__ import annotations

import dataclasses
import math
import re

import pytest
import torch
from tensordict.nn import TensorDictModule

from navrl.baselines import straight_controller
from navrl.config import load, to_game_config
from navrl.config.schema import ConfigError
from navrl.config.train_schema import ValidationConfig
from navrl.game import NavigationGame
from navrl.game.scripted import ScriptedAdversary
from navrl.training import Trainer
from navrl.training.checkpoint import load_checkpoint
from navrl.training.validation import RowOpponents, Validator
from tests.training.conftest import tiny_config

QUICK = dict(episodes=2, scene_episodes=2, time_limit=3.0, scene_time_limit=3.0)


def _game(*overrides: str):
    return to_game_config(load("game.yaml", ["scenario=mixed", "env.compile=false", *overrides]))


def _parked():
    """A navigator that never moves: it can only time out (or be hit)."""
    return TensorDictModule(
        lambda polar: torch.zeros(*polar.shape[:-1], 2),
        in_keys=[("navigator", "observation", "goal_polar")],
        out_keys=[("navigator", "action")],
    )


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("validation.every=-1", "validation.every"),
        ("validation.start_tau=1.5", "validation.start_tau"),
        ("validation.opponents=[pursuit,dancer]", "validation.opponents[1]"),
        ("validation.scenes=[maze]", "validation.scenes[0]"),
        ("validation.max_speed=0", "validation.max_speed"),
        ("validation.episodes=0", "validation.episodes"),
        ("validation.scene_jitter=-0.1", "validation.scene_jitter"),
        ("validation.scene_floor=1.5", "validation.scene_floor"),
        ("validation.later_margin=-0.01", "validation.later_margin"),
        ("validation.scene_time_ceiling=0", "validation.scene_time_ceiling"),
        ("validation.scene_time_ceiling=-1", "validation.scene_time_ceiling"),
        ("validation.later_margin=1", "validation.later_margin"),
        ("validation.time_limit=0", "validation.time_limit"),
        ("validation.scene_time_limit=-1", "validation.scene_time_limit"),
    ],
)
def test_bad_validation_values_name_their_key(override, key):
    with pytest.raises(ConfigError, match=f"invalid config value {re.escape(key)}="):
        tiny_config(override)


def test_a_scene_the_arena_cannot_hold_fails_at_start_up():
    cfg = dataclasses.replace(ValidationConfig(), scene_navigators=200)
    with pytest.raises(ConfigError, match=r"validation\.scene_navigators"):
        Validator(cfg, _game())


def test_each_row_is_driven_by_its_own_strategy():
    game = _game("scenario.tau=1.0")
    env = NavigationGame(dataclasses.replace(game, num_envs=8))
    td = env.reset()
    opponents = ["pursuit", "blocker", "still", "lead"]
    index = torch.arange(8) % 4
    mixed = RowOpponents(game, opponents, index)(td.clone()).get(("adversary", "action"))
    for i, name in enumerate(opponents):
        alone = ScriptedAdversary(game.env, 1, name)(td.clone()).get(("adversary", "action"))
        assert torch.equal(mixed[index == i], alone[index == i]), name
    assert (mixed[index == 2] == 0).all() and (mixed[index == 0].abs() > 0).any()


def test_learned_rows_take_the_learned_actions():
    game = _game("scenario.tau=1.0")
    env = NavigationGame(dataclasses.replace(game, num_envs=4))
    td = env.reset()
    learned = TensorDictModule(
        lambda goal: torch.full((*goal.shape[:-1], 2), 0.25),
        in_keys=[("adversary", "observation", "goal")],
        out_keys=[("adversary", "action")],
    )
    out = RowOpponents(game, ["still", "learned"], torch.tensor([0, 1, 0, 1]), learned)(td)
    action = out.get(("adversary", "action"))
    assert (action[1::2] == 0.25).all() and (action[0::2] == 0).all()


def test_a_parked_robot_scores_zero_and_straight_driving_scores_above_it():
    cfg = dataclasses.replace(ValidationConfig(), opponents=["still", "pursuit"], **QUICK)
    validator = Validator(cfg, _game())
    parked = validator(_parked(), None)
    assert parked["validation/score"] == 0.0
    assert set(parked) == {
        "validation/vs_still/success_rate",
        "validation/vs_pursuit/success_rate",
        "validation/circle/success_rate",
        "validation/circle/extra_time",
        "validation/score",
    }
    assert math.isnan(parked["validation/circle/extra_time"])  # no robot arrived: no extra time
    cfg = dataclasses.replace(cfg, opponents=["still"], scenes=[], episodes=8, time_limit=12.0)
    straight = Validator(cfg, _game())(straight_controller(), None)
    # Goals 4-5.5 m away at 1 m/s: driving straight arrives unless a standing adversary is in the way.
    assert straight["validation/score"] > 0.3
    # Two robots with goals 4-5.5 m apart in a random scene mostly arrive, each at least as late
    # as its straight-line bound at 1 m/s, and at most the scene's time limit.
    cfg = dataclasses.replace(
        cfg, opponents=[], scenes=["random"], scene_navigators=2, scene_episodes=8, scene_time_limit=12.0
    )
    scene = Validator(cfg, _game())(straight_controller(), None)
    assert scene["validation/random/success_rate"] > 0.5
    assert 0.0 <= scene["validation/random/extra_time"] < cfg.scene_time_limit


def test_validation_is_seeded_and_leaves_the_training_rng_alone():
    cfg = dataclasses.replace(ValidationConfig(), **QUICK)
    validator = Validator(cfg, _game())
    torch.manual_seed(5)
    before = torch.get_rng_state()
    first = validator(straight_controller(), None)
    assert torch.equal(torch.get_rng_state(), before)
    assert validator(straight_controller(), None) == first


def test_trainer_keeps_the_best_validated_iteration(tmp_path):
    cfg = tiny_config(
        "iterations=3",
        "validation.every=1",
        "validation.start_tau=0",
        "validation.episodes=1",
        "validation.scene_episodes=1",
        "validation.time_limit=2",
        "validation.scene_time_limit=2",
    )
    trainer = Trainer(cfg, tmp_path)
    summary = trainer.run()
    scored = [(h["iteration"], h["validation/score"]) for h in trainer.history if "validation/score" in h]
    assert [i for i, _ in scored] == [1, 2, 3]
    best_iteration, best_score = max(scored, key=lambda x: (x[1], x[0]))  # a tie: the latest
    assert summary["best"]["iteration"] == best_iteration
    assert summary["best"]["score"] == pytest.approx(best_score)
    # The selected actors are evaluated on the final evaluation's episodes too.
    assert 0.0 <= summary["best_eval_tau1"]["success_rate"] <= 1.0
    assert summary["best_eval_tau0"].keys() == summary["eval_tau0"].keys()
    best = load_checkpoint(tmp_path / "checkpoints" / "best.pt")
    assert best["iteration"] == best_iteration
    assert load_checkpoint(tmp_path / "best_policy.pt")["modules"].keys() == {
        "navigator_actor",
        "adversary_actor",
    }
    # The record survives a resume.
    resumed = Trainer(tiny_config(f"resume={tmp_path / 'checkpoints' / 'last.pt'}"), tmp_path / "r")
    assert resumed.best == trainer.best


class _ScriptedScores:
    """A validator whose scores are given: (score, circle rate[, circle extra time s]) per call,
    in order (the extra time 2.5 s when not given)."""

    def __init__(self, script):
        self.scenes = {"circle": None}
        self.script = iter(script)

    def __call__(self, navigator, adversary):
        score, circle, *extra = next(self.script)
        return {
            "validation/circle/success_rate": circle,
            "validation/circle/extra_time": extra[0] if extra else 2.5,
            "validation/score": score,
        }


@pytest.mark.parametrize(("floor", "kept"), [(0.0, 1), (0.9, 2), (1.0, 1)])
def test_scene_floor_ranks_iterations_that_hold_their_scenes_first(tmp_path, capsys, floor, kept):
    cfg = tiny_config("validation.every=1", "validation.start_tau=0", f"validation.scene_floor={floor}")
    trainer = Trainer(cfg, tmp_path)
    # Iteration 1 scores best but loses circle, 2 alone holds 90% of it, 3 is between them. With
    # no floor the score decides; at 0.9 only 2 holds it; at 1.0 none does: the score decides again.
    trainer.validator = _ScriptedScores([(0.9, 0.5), (0.6, 0.95), (0.8, 0.4)])
    for iteration in (1, 2, 3):
        trainer.iteration = iteration
        trainer.history.append({"iteration": iteration})
        trainer._validate(None)
    assert trainer.best["iteration"] == kept
    assert trainer.best["scene_floor_held"] == (floor < 1.0)
    assert load_checkpoint(tmp_path / "checkpoints" / "best.pt")["iteration"] == kept
    # The scene under the floor is named with a decimal (rounded, 95% and a 95% floor look alike).
    said = capsys.readouterr()
    if floor == 0.9:
        assert "below scene_floor 90.0%: circle 50.0%" in said.out + said.err
    # Each scene's extra time follows its rate.
    assert "circle 50% +2.5 s" in said.out + said.err


@pytest.mark.parametrize(("margin", "kept"), [(0.0, 2), (0.02, 4), (0.05, 5)])
def test_later_margin_keeps_a_later_iteration_within_it_of_the_best(tmp_path, margin, kept):
    cfg = tiny_config(
        "validation.every=1",
        "validation.start_tau=0",
        "validation.scene_floor=0.9",
        f"validation.later_margin={margin}",
    )
    trainer = Trainer(cfg, tmp_path)
    # Held scores 0.80, 0.82, 0.79, 0.805, 0.78; iteration 6 scores 0.9 but loses circle. Margin 0:
    # the best (2); 0.02: the last within 0.80 of the top (4, not 5); 0.05: the last held (5), and
    # the top stays 0.82, so iteration 5 is measured against 2 and not against 4.
    trainer.validator = _ScriptedScores(
        [(0.80, 0.95), (0.82, 0.95), (0.79, 0.95), (0.805, 0.95), (0.78, 0.95), (0.9, 0.5)]
    )
    for iteration in range(1, 7):
        trainer.iteration = iteration
        trainer.history.append({"iteration": iteration})
        trainer._validate(None)
    assert trainer.best["iteration"] == kept and trainer.best["top_score"] == pytest.approx(0.82)
    assert load_checkpoint(tmp_path / "checkpoints" / "best.pt")["iteration"] == kept


@pytest.mark.parametrize(("ceiling", "kept"), [(None, 2), (3.0, 3), (2.0, 4)])
def test_scene_time_ceiling_ranks_the_fast_enough_first(tmp_path, capsys, ceiling, kept):
    cfg = tiny_config(
        "validation.every=1",
        "validation.start_tau=0",
        "validation.scene_floor=0.9",
        f"validation.scene_time_ceiling={'null' if ceiling is None else ceiling}",
    )
    trainer = Trainer(cfg, tmp_path)
    # 1-3 hold circle: 1 at +4 s, 2 with its extra time NaN (no robot arrived), 3 at +2.5 s; 4
    # loses circle at +1 s. No ceiling: the best held score (2). 3 s: only 3 is fast enough (the
    # NaN never counts as fast). 2 s: none holds both, so the score alone decides (4).
    trainer.validator = _ScriptedScores(
        [(0.9, 0.95, 4.0), (0.95, 0.95, math.nan), (0.7, 0.95, 2.5), (0.99, 0.5, 1.0)]
    )
    for iteration in (1, 2, 3, 4):
        trainer.iteration = iteration
        trainer.history.append({"iteration": iteration})
        trainer._validate(None)
    assert trainer.best["iteration"] == kept
    assert trainer.best["scene_floor_held"] == (ceiling != 2.0)
    said = capsys.readouterr()
    if ceiling == 3.0:
        assert "above scene_time_ceiling 3.00 s: circle +4.00 s" in said.out + said.err
        assert "above scene_time_ceiling 3.00 s: circle +nan s" in said.out + said.err


def test_validation_does_not_change_what_is_trained(tmp_path):
    plain = Trainer(tiny_config(), tmp_path / "plain")
    plain.run()
    validated = Trainer(
        tiny_config(
            "validation.every=1",
            "validation.start_tau=0",
            "validation.episodes=1",
            "validation.time_limit=2",
            "validation.scene_time_limit=2",
        ),
        tmp_path / "v",
    )
    validated.run()
    assert validated.best is not None
    for name, module in plain.modules.items():
        for a, b in zip(module.state_dict().values(), validated.modules[name].state_dict().values()):
            assert torch.equal(a, b), name


def test_validation_waits_for_start_tau(tmp_path):
    summary = Trainer(tiny_config("validation.every=1", "validation.episodes=1"), tmp_path).run()
    # tau stays 0 in the tiny discrete run: never validated, no best.pt.
    assert summary["best"] is None and not (tmp_path / "checkpoints" / "best.pt").exists()


def test_ship_takes_the_selected_iteration(tmp_path):
    from navrl.training.pretrained import ship

    cfg = tiny_config(
        "validation.every=1",
        "validation.start_tau=0",
        "validation.episodes=1",
        "validation.time_limit=2",
        "validation.scene_time_limit=2",
    )
    Trainer(cfg, tmp_path).run()
    (shipped,) = [p for p in ship(tmp_path, "tiny", tmp_path / "ship") if p.suffix == ".pt"]
    assert shipped.read_bytes() == (tmp_path / "best_policy.pt").read_bytes()


def test_a_schedule_that_never_reaches_start_tau_warns_at_start_up(tmp_path):
    import warnings as _warnings

    from tests.training.conftest import tiny_config

    never = ("schedule=linear", "schedule.horizon=1000", "validation.every=1")
    with pytest.warns(UserWarning, match=r"validation\.start_tau=1\.0 is never reached"):
        Trainer(tiny_config(*never), tmp_path / "a")
    with _warnings.catch_warnings():
        _warnings.simplefilter("error", UserWarning)
        Trainer(tiny_config(*never, "validation.start_tau=0.0"), tmp_path / "b")
        Trainer(tiny_config("schedule=linear", "schedule.horizon=2", "validation.every=1"), tmp_path / "c")

"""The teacher term (TrainConfig.teacher): the actor's command moves towards the teacher's."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from navrl.baselines import make_controller
from navrl.config.schema import ConfigError
from navrl.training import Trainer
from navrl.training.collectors import flatten_batch
from navrl.training.ppo import TEACHER_KEY, TEACHER_MASK_KEY, PPOLearner, balanced_indices
from tests.training.conftest import TINY, tiny_config

# v, omega: near the corner of the navigator's command box, far from an untrained actor's centre.
TARGET = (0.9, 0.8)


class ConstantTeacher(TensorDictModuleBase):
    """Commands ``command`` (m/s, rad/s; TARGET by default) for the protagonist of every row."""

    def __init__(self, command: tuple[float, float] = TARGET) -> None:
        super().__init__()
        self.command = command
        self.in_keys = [("state", "pose")]
        self.out_keys = [("navigator", "action")]

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        pose = td.get(("state", "pose"))
        command = pose.new_tensor(self.command).expand(*pose.shape[:-2], 1, 2)
        td.set(("navigator", "action"), command)
        return td


def _one_batch(trainer: Trainer) -> TensorDictBase:
    """One collected batch [rows, time] of the trainer's collector."""
    collector = trainer._collector(1)
    try:
        return next(iter(collector))
    finally:
        collector.shutdown()


def _command_error(trainer: Trainer) -> float:
    """Mean |deterministic command - TARGET| over a fresh collected batch, per dim scaled by range."""
    data = _one_batch(trainer)
    with torch.no_grad():
        dist = trainer.modules["navigator_actor"].get_dist(data.reshape(-1))
    target = torch.tensor(TARGET)
    return float(((dist.deterministic_sample - target).abs() / (dist.high - dist.low)).mean())


LEARN = ["iterations=3", "algo.lr=3e-3", "algo.entropy_coeff=0", "teacher.until=1.0"]


def test_teacher_pulls_the_deterministic_command_towards_its_own(tmp_path):
    taught = Trainer(
        tiny_config(*LEARN, "teacher.controller=constant", "teacher.weight=20"),
        tmp_path / "t",
        teacher=ConstantTeacher(),
    )
    plain = Trainer(tiny_config(*LEARN), tmp_path / "p")
    before = _command_error(taught)
    taught.run()
    plain.run()
    after, untaught = _command_error(taught), _command_error(plain)
    # An untrained actor commands the box's centre: about a third of the range away per dim.
    assert before > 0.25
    assert after < 0.5 * before, (before, after)
    assert untaught > 0.8 * before, (before, untaught)
    # The weight decays linearly to 0 at teacher.until x iterations (here the end of the run).
    weights = [row["teacher_weight"] for row in taught.history]
    assert weights == pytest.approx([20.0, 20.0 * 2 / 3, 20.0 / 3])
    assert "teacher_weight" not in plain.history[0]
    assert all(row["navigator/loss_imitation"] >= 0 for row in taught.history)
    assert taught.history[-1]["navigator/loss_imitation"] < taught.history[0]["navigator/loss_imitation"]


def test_imitation_loss_is_the_scaled_squared_error_over_valid_samples(tmp_path):
    trainer = Trainer(tiny_config(), tmp_path)
    data = _one_batch(trainer).reshape(-1)[:10]
    actor = trainer.modules["navigator_actor"]
    dist = actor.get_dist(data)
    command = dist.deterministic_sample.detach()
    span = dist.high - dist.low
    # The teacher one full range above in v, agreeing in omega: error (1^2 + 0^2) / 2 per sample.
    data.set(TEACHER_KEY, command + torch.stack([span[0], span[0] * 0], -1).expand_as(command))
    valid = torch.zeros(10, 1, 1, dtype=torch.bool)
    valid[:4] = True
    data.set(("navigator", "valid"), valid)
    assert float(PPOLearner.imitation_loss(actor, data)) == pytest.approx(0.5, rel=1e-5)
    # Invalid samples (the robot had stopped) count for nothing, however wrong the teacher is.
    data.get(TEACHER_KEY)[4:] += 100.0
    assert float(PPOLearner.imitation_loss(actor, data)) == pytest.approx(0.5, rel=1e-5)


@pytest.mark.timeout(300)
def test_the_oracle_labels_the_collected_batch(tmp_path):
    cfg = tiny_config("iterations=1", "teacher.controller=oracle", "teacher.weight=1")
    trainer = Trainer(cfg, tmp_path, teacher=make_controller("oracle", cfg.game()))
    trainer.run()
    row = trainer.history[0]
    assert row["teacher_weight"] == 1.0 and row["navigator/loss_imitation"] > 0
    assert row["time/teacher_s"] > 0


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("teacher.weight=-1", "teacher.weight"),
        ("teacher.weight=inf", "teacher.weight"),
        ("teacher.until=0", "teacher.until"),
        ("teacher.until=1.5", "teacher.until"),
        ("teacher.mode=both", "teacher.mode"),
        ("teacher.mode=imitate", "teacher.mode"),  # imitation of no teacher: nothing to learn from
        ("teacher.steps=-1", "teacher.steps"),
        ("teacher.steps=1.5", "teacher.steps"),
        ("teacher.steps=4", "teacher.steps"),  # replay steps with no teacher
        ("teacher.replay=0", "teacher.replay"),
    ],
)
def test_invalid_teacher_settings_name_their_key(override, key):
    with pytest.raises(ConfigError, match=key):
        tiny_config(override)


def test_a_teacher_needs_adversaries_and_a_module(tmp_path):
    with pytest.raises(ConfigError, match=r"teacher\.controller"):
        tiny_config("experiment=drlmaca", "teacher.controller=oracle")
    with pytest.raises(ConfigError, match=r"teacher\.controller"):
        Trainer(tiny_config("teacher.controller=oracle"), tmp_path)
    with pytest.raises(ConfigError, match=r"teacher\.controller"):
        Trainer(tiny_config(), tmp_path, teacher=ConstantTeacher())


@pytest.mark.parametrize("name", ["xray", "clairvoyant"])  # unknown; known but evaluation-only
def test_cli_refuses_an_unknown_teacher_in_one_line(tmp_path, name):
    env = {**os.environ, "WANDB_MODE": "offline"}
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "navrl.cli.train",
            *TINY,
            f"teacher.controller={name}",
            f"hydra.run.dir={tmp_path}",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=240,
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert lines[-1].startswith(f"navrl-train: invalid config value teacher.controller='{name}'"), out.stderr
    assert "oracle" in lines[-1] and "clairvoyant" not in lines[-1].split("allowed", 1)[-1]
    assert "Traceback" not in out.stderr


ROUTED = ["env.opponents.scripted_fraction=0.5", "env.opponents.strategies=[pursuit]", "teacher.weight=1"]


def _labelled_batch(trainer: Trainer) -> TensorDictBase:
    data = _one_batch(trainer)
    trainer._label_with_teacher(data)
    return data


def test_a_routed_teacher_labels_only_the_rows_of_its_opponent_kind(tmp_path):
    cfg = tiny_config(*ROUTED, "teacher.routes.pursuit=fixed")
    trainer = Trainer(cfg, tmp_path, teacher={"pursuit": ConstantTeacher(TARGET)})
    data = _labelled_batch(trainer)
    pursued = data.get(("state", "opponent")).reshape(data.shape) == 1  # code 1: scripted pursuit
    assert pursued.any() and (~pursued).any()  # both kinds in the batch, or the test proves nothing
    assert torch.equal(data.get(TEACHER_MASK_KEY)[..., 0, 0], pursued)
    labels = data.get(TEACHER_KEY)
    assert torch.allclose(labels[pursued], torch.tensor(TARGET).expand_as(labels[pursued]))
    # The learned adversaries' rows carry no label, and the loss does not read them.
    actor = trainer.modules["navigator_actor"]
    flat = data.reshape(-1)
    before = float(PPOLearner.imitation_loss(actor, flat))
    flat.get(TEACHER_KEY)[~pursued.reshape(-1)] += 100.0
    assert float(PPOLearner.imitation_loss(actor, flat)) == pytest.approx(before, rel=1e-6)


def test_the_default_teacher_labels_the_rows_no_route_takes(tmp_path):
    cfg = tiny_config(*ROUTED, "teacher.controller=fixed", "teacher.routes.pursuit=fixed")
    other = (0.1, -0.5)
    teachers = {"*": ConstantTeacher(other), "pursuit": ConstantTeacher(TARGET)}
    trainer = Trainer(cfg, tmp_path, teacher=teachers)
    data = _labelled_batch(trainer)
    pursued = data.get(("state", "opponent")).reshape(data.shape) == 1
    labels = data.get(TEACHER_KEY)
    assert data.get(TEACHER_MASK_KEY).all()
    assert torch.allclose(labels[pursued], torch.tensor(TARGET).expand_as(labels[pursued]))
    assert torch.allclose(labels[~pursued], torch.tensor(other).expand_as(labels[~pursued]))


def test_routed_distillation_moves_only_the_routed_rows_commands(tmp_path):
    cfg = tiny_config(*LEARN, *ROUTED, "teacher.weight=20", "teacher.routes.pursuit=fixed")
    trainer = Trainer(cfg, tmp_path, teacher={"pursuit": ConstantTeacher(TARGET)})
    trainer.run()
    losses = [row["navigator/loss_imitation"] for row in trainer.history]
    assert losses[-1] < losses[0], losses


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["+teacher.routes.xray=oracle"], r"teacher\.routes="),  # not an opponent kind
        (["teacher.routes.pursuit=oracle"], r"teacher\.routes\.pursuit"),  # no scripted rows drawn
        ([*ROUTED, "teacher.routes.pool=oracle"], r"teacher\.routes\.pool"),  # no pool rows drawn
        ([*ROUTED, "teacher.routes.pursuit=' '"], r"teacher\.routes\.pursuit"),
        (["experiment=drlmaca", "teacher.routes.learned=oracle"], r"teacher\.routes"),
    ],
)
def test_invalid_routes_name_their_key(overrides, key):
    with pytest.raises(ConfigError, match=key):
        tiny_config(*overrides)


def test_routes_need_their_modules(tmp_path):
    cfg = tiny_config(*ROUTED, "teacher.routes.pursuit=oracle")
    with pytest.raises(ConfigError, match=r"teacher\.routes"):
        Trainer(cfg, tmp_path)
    with pytest.raises(ConfigError, match=r"teacher\.routes"):
        Trainer(cfg, tmp_path, teacher=ConstantTeacher(TARGET))  # a module for "*", none for pursuit


def test_a_learned_policy_teaches_its_deterministic_command(tmp_path):
    from navrl.cli.train import build_teachers
    from navrl.evaluation.controllers import build_controller

    cfg = tiny_config(*ROUTED, "teacher.routes.pursuit=navrl_robust")
    teachers = build_teachers(cfg)
    assert set(teachers) == {"pursuit"}
    trainer = Trainer(cfg, tmp_path, teacher=teachers)
    data = _labelled_batch(trainer)
    rows = data[data.get(TEACHER_MASK_KEY)[..., 0, 0]]
    expected = build_controller("navrl_robust", cfg.game())(rows.select(*teachers["pursuit"].in_keys))
    assert torch.allclose(rows.get(TEACHER_KEY), expected.get(("navigator", "action")), atol=1e-5)


def test_a_policy_teacher_with_another_lidar_is_refused_naming_the_route():
    from navrl.cli.train import build_teachers

    cfg = tiny_config(*ROUTED, "env.lidar.n_beams=90", "teacher.routes.pursuit=navrl_robust")
    with pytest.raises(ConfigError, match=r"teacher\.routes\.pursuit.*n_beams"):
        build_teachers(cfg)
    with pytest.raises(ConfigError, match=r"teacher\.routes\.pursuit='nope\.pt'"):
        build_teachers(tiny_config(*ROUTED, "teacher.routes.pursuit=nope.pt"))


def test_imitate_mode_needs_a_positive_weight():
    with pytest.raises(ConfigError, match=r"teacher\.weight"):
        tiny_config("teacher.controller=oracle", "teacher.mode=imitate", "teacher.weight=0")


def _max_change(before: list[torch.Tensor], module: torch.nn.Module) -> float:
    return max(float((p.detach() - b).abs().max()) for b, p in zip(before, module.parameters(), strict=True))


@pytest.mark.parametrize("mode", ["imitate", "mix"])
def test_imitate_mode_trains_the_actor_on_the_teachers_labels_only(tmp_path, mode):
    trainer = Trainer(
        tiny_config("teacher.controller=constant", f"teacher.mode={mode}", "algo.lr=3e-3"),
        tmp_path,
        teacher=ConstantTeacher(),
    )
    actor, critic = trainer.modules["navigator_actor"], trainer.modules["navigator_critic"]
    data = flatten_batch(_one_batch(trainer))
    trainer.learner.compute_advantages(data, None)
    trainer.learner.teacher_weight = 1.0
    trainer._label_with_teacher(data)
    labelled = data.get(TEACHER_MASK_KEY).clone()
    # No sample labelled: in imitate mode nothing pulls the actor (PPO's objective is dropped),
    # while its critic still learns; in mix mode PPO moves the actor anyway.
    data.set(TEACHER_MASK_KEY, torch.zeros_like(labelled))
    actor_before = [p.detach().clone() for p in actor.parameters()]
    critic_before = [p.detach().clone() for p in critic.parameters()]
    trainer.learner.update(data)
    assert _max_change(critic_before, critic) > 0
    if mode == "mix":
        assert _max_change(actor_before, actor) > 0
        return
    assert _max_change(actor_before, actor) == 0.0
    # Labelled again: the actor moves, towards the teacher's command.
    data.set(TEACHER_MASK_KEY, labelled)
    error_before = float(PPOLearner.imitation_loss(actor, data).detach())
    for _ in range(3):
        trainer.learner.update(data)
    assert _max_change(actor_before, actor) > 0
    assert float(PPOLearner.imitation_loss(actor, data).detach()) < 0.5 * error_before


def test_replay_steps_pull_the_actor_from_the_aggregated_samples_of_recent_iterations(tmp_path):
    trainer = Trainer(
        tiny_config(
            "iterations=3",
            "algo.entropy_coeff=0",
            "teacher.controller=constant",
            "teacher.mode=imitate",
            "teacher.until=1.0",
            "teacher.steps=30",
            "teacher.replay=2",
        ),
        tmp_path,
        teacher=ConstantTeacher(),
    )
    before = _command_error(trainer)
    trainer.run()
    after = _command_error(trainer)
    assert after < 0.5 * before, (before, after)
    # The aggregated set holds the labelled samples of the last 2 iterations, no more.
    sizes = [row["teacher_replay_samples"] for row in trainer.history]
    per_iteration = sizes[0]
    assert per_iteration > 0 and sizes[1] == pytest.approx(2 * per_iteration, rel=0.2)
    assert len(trainer._replay) == 2 and sizes[2] == pytest.approx(sizes[1], rel=0.2)
    # The replay steps replace the imitation term of PPO's minibatches.
    assert all("navigator/loss_imitation" not in row for row in trainer.history)
    replay_losses = [row["navigator/loss_imitation_replay"] for row in trainer.history]
    assert replay_losses[-1] < replay_losses[0]


def test_balanced_indices_draw_each_group_equally():
    generator = torch.Generator().manual_seed(0)
    groups = [torch.arange(0, 1000), torch.arange(1000, 1010), torch.arange(1010, 1013)]
    idx = balanced_indices(groups, 301, generator)
    counts = [int(((idx >= g.min()) & (idx <= g.max())).sum()) for g in groups]
    assert counts == [101, 100, 100]
    # An empty group (a kind absent from the replay) is skipped, not drawn from.
    idx = balanced_indices([torch.arange(5), torch.arange(0)], 8, generator)
    assert idx.numel() == 8 and int(idx.max()) < 5


def test_balanced_indices_give_the_first_group_its_share():
    generator = torch.Generator().manual_seed(0)
    groups = [torch.arange(0, 10), torch.arange(10, 1000), torch.arange(1000, 1003)]
    idx = balanced_indices(groups, 200, generator, first_share=0.4)
    counts = [int(((idx >= g.min()) & (idx <= g.max())).sum()) for g in groups]
    assert counts == [80, 60, 60]
    # With no other group left, the first takes the whole minibatch.
    idx = balanced_indices([torch.arange(5), torch.arange(0)], 8, generator, first_share=0.25)
    assert idx.numel() == 8 and int(idx.max()) < 5


def _kinds_drawn(tmp_path, kinds: list[int], balance: bool, scene_share: float | None = None) -> torch.Tensor:
    """The ("state", "opponent") codes of every sample 20 replay minibatches drew, from labelled
    samples whose codes are ``kinds`` (one per sample)."""
    cfg = tiny_config("teacher.controller=constant", "teacher.steps=1")
    trainer = Trainer(cfg, tmp_path, teacher=ConstantTeacher())
    data = flatten_batch(_one_batch(trainer))
    trainer.learner.teacher_weight = 1.0
    trainer._label_with_teacher(data)
    samples = trainer._labelled_samples(data)[: len(kinds)]
    code = torch.tensor(kinds, dtype=samples.get(("state", "opponent")).dtype).reshape(-1, 1)
    samples.set(("state", "opponent"), code)
    seen = []
    original = PPOLearner.imitation_loss

    def spy(actor_, batch):
        seen.append(batch.get(("state", "opponent")).reshape(-1))
        return original(actor_, batch)

    trainer.learner.imitation_loss = spy
    trainer.learner.imitate(samples, 20, balance, torch.Generator().manual_seed(0), scene_share)
    return torch.cat(seen)


@pytest.mark.parametrize("scene_share", [None, 0.6])
def test_imitate_gives_the_scene_samples_their_share(tmp_path, scene_share):
    from navrl.config.schema import SCENE_KIND_CODE

    # 60 samples of kind 0, 20 of kind 3 and 10 scene samples.
    seen = _kinds_drawn(tmp_path, [0] * 60 + [3] * 20 + [SCENE_KIND_CODE] * 10, True, scene_share)
    scene = float((seen == SCENE_KIND_CODE).float().mean())
    kind3 = float((seen == 3).float().mean())
    # Each minibatch splits whole samples: a share is exact to one sample of the minibatch.
    one = 1 / (seen.numel() / 20) + 1e-9
    if scene_share is None:
        assert scene == pytest.approx(1 / 3, abs=one) and kind3 == pytest.approx(1 / 3, abs=one)
    else:
        assert scene == pytest.approx(0.6, abs=one) and kind3 == pytest.approx(0.2, abs=one)


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        (("teacher.scene_share=1.0",), r"teacher\.scene_share=1\.0.*\(0, 1\)"),
        (
            ("teacher.scene_share=0.3", "teacher.balance_kinds=false"),
            r"teacher\.scene_share=0\.3.*balance_kinds",
        ),
    ],
)
def test_scene_share_is_validated(overrides, match):
    with pytest.raises(ConfigError, match=match):
        tiny_config(*SCENE, "teacher.steps=2", "teacher.balance_kinds=true", *overrides)


@pytest.mark.parametrize("balance", [False, True])
def test_imitate_balances_the_opponent_kinds_on_request(tmp_path, balance):
    # 60 samples of kind 0 and 4 of kind 3 (a scripted strategy): balanced draws see kind 3 half the time.
    share = float((_kinds_drawn(tmp_path, [0] * 60 + [3] * 4, balance) == 3).float().mean())
    if balance:
        assert share == pytest.approx(0.5, abs=0.02)
    else:
        assert share < 0.2


class SceneTeacher(TensorDictModuleBase):
    """Commands ``command`` for every navigator of a row (the self-play rows hold several)."""

    def __init__(self, command: tuple[float, float]) -> None:
        super().__init__()
        self.command = command
        self.in_keys = [("navigator", "observation", "velocity")]
        self.out_keys = [("navigator", "action")]

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        velocity = td.get(("navigator", "observation", "velocity"))
        td.set(("navigator", "action"), velocity.new_tensor(self.command).expand(*velocity.shape[:-1], 2))
        return td


SCENE = ["scene_rows.envs=2", "scene_rows.navigators=3", "scene_rows.horizon=8", "teacher.scene=scene.pt"]
SCENE_TARGET = (0.2, -0.6)


def test_the_scene_teacher_labels_every_robot_of_the_self_play_rows_into_the_replay(tmp_path):
    from navrl.config.schema import SCENE_KIND_CODE

    cfg = tiny_config(
        *SCENE, "iterations=3", "algo.entropy_coeff=0", "teacher.controller=constant", "teacher.mode=imitate",
        "teacher.until=1.0", "teacher.steps=30", "teacher.replay=1", "teacher.balance_kinds=true",
    )  # fmt: skip
    teachers = {"*": ConstantTeacher(), "scene": SceneTeacher(SCENE_TARGET)}
    trainer = Trainer(cfg, tmp_path, teacher=teachers)
    trainer.run()
    replay = trainer._replay[-1]
    code = replay.get(("state", "opponent")).reshape(-1)
    scene = code == SCENE_KIND_CODE
    # Every robot of every self-play step is one sample (2 envs x 8 steps x 3 robots), labelled by
    # the scene teacher; the game's rows keep the default teacher's label.
    assert int(scene.sum()) == 2 * 8 * 3 and int((~scene).sum()) > 0
    labels = replay.get(TEACHER_KEY)
    assert labels.shape[1:] == (1, 2)
    assert torch.allclose(labels[scene], torch.tensor(SCENE_TARGET).expand_as(labels[scene]))
    assert torch.allclose(labels[~scene], torch.tensor(TARGET).expand_as(labels[~scene]))
    # The replay steps read both kinds, drawn equally (balance_kinds): the two constant teachers
    # pull the actor to the midpoint of their commands, on a self-play step as on a game step.
    batch = next(iter(trainer._scene_batches(8))).reshape(-1)
    with torch.no_grad():
        dist = trainer.modules["navigator_actor"].get_dist(batch)
    midpoint = (torch.tensor(SCENE_TARGET) + torch.tensor(TARGET)) / 2
    error = (dist.deterministic_sample - midpoint).abs() / (dist.high - dist.low)
    far = (torch.tensor(SCENE_TARGET) - midpoint).abs() / (dist.high - dist.low)
    assert float(error.mean()) < 0.25 * float(far.mean()), (float(error.mean()), float(far.mean()))


def test_scene_labels_join_the_in_minibatch_imitation_term(tmp_path):
    cfg = tiny_config(*SCENE, "teacher.controller=constant", "iterations=1")
    trainer = Trainer(cfg, tmp_path, teacher={"*": ConstantTeacher(), "scene": SceneTeacher(SCENE_TARGET)})
    trainer.run()
    assert trainer.history[0]["navigator/scene/loss_imitation"] > 0


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["teacher.scene=scene.pt"], r"teacher\.scene='scene\.pt'.*scene_rows\.envs"),  # no scene rows
        ([*SCENE, "teacher.scene=' '"], r"teacher\.scene"),
        ([*SCENE, "model.privileged_actor=true"], r"teacher\.scene"),
    ],
)
def test_invalid_scene_teachers_name_their_key(overrides, key):
    with pytest.raises(ConfigError, match=key):
        tiny_config(*overrides)


def test_the_scene_teacher_needs_its_module_and_a_policy(tmp_path):
    from navrl.cli.train import build_teachers

    cfg = tiny_config(*SCENE, "teacher.controller=constant")
    with pytest.raises(ConfigError, match=r"teacher\.scene"):
        Trainer(cfg, tmp_path, teacher={"*": ConstantTeacher()})
    with pytest.raises(ConfigError, match=r"teacher\.scene='clairvoyant'.*shipped policy"):
        build_teachers(tiny_config(*SCENE[:-1], "teacher.scene=clairvoyant"))  # evaluation cells only
    assert set(build_teachers(tiny_config(*SCENE[:-1], "teacher.scene=navrl_robust"))) == {"scene"}


def test_a_teacher_with_fewer_frames_reads_the_newest_frames_of_a_longer_history():
    """A student stacking 5 LIDAR frames is taught by a 3-frame policy: the teacher reads only the
    newest 3 (oldest first), and gives there what it gives in its own env; other layouts fail."""
    from navrl.cli.train import build_teachers
    from navrl.evaluation.controllers import LatestFrames, build_controller
    from navrl.game import NavigationGame

    cfg = tiny_config("env.lidar.n_frames=5", "teacher.controller=navrl_robust")
    teacher = build_teachers(cfg)["*"]
    assert isinstance(teacher, LatestFrames) and teacher.n_frames == 3
    long_td = NavigationGame(cfg.game()).rollout(6)[:, -1]  # a few steps: the frames differ
    lidar = long_td.get(("navigator", "observation", "lidar"))
    assert lidar.shape[-2] == 5 and not torch.equal(lidar[..., 0, :], lidar[..., -1, :])
    short = long_td.select(*teacher.in_keys).clone()
    short.set(("navigator", "observation", "lidar"), lidar[..., -3:, :].clone())
    own = build_controller("navrl_robust", tiny_config().game())(short).get(("navigator", "action"))
    assert torch.allclose(teacher(long_td.clone()).get(("navigator", "action")), own)
    with pytest.raises(ConfigError, match=r"teacher\.controller='navrl_robust'.*n_beams"):
        build_teachers(tiny_config("env.lidar.n_beams=90", "teacher.controller=navrl_robust"))
    with pytest.raises(ConfigError, match=r"teacher\.controller='navrl_robust'.*n_frames"):
        build_teachers(tiny_config("env.lidar.n_frames=2", "teacher.controller=navrl_robust"))


def test_a_baseline_scene_teacher_labels_the_self_play_rows_from_their_state(tmp_path):
    """ORCA as ``teacher.scene``: built for the self-play rows' env (3 robots, no adversaries), its
    labels are ORCA's own commands on those rows' privileged state."""
    from navrl.cli.train import build_teachers
    from navrl.training.collectors import make_scene_collector

    cfg = tiny_config(*SCENE[:-1], "teacher.scene=orca")
    teacher = build_teachers(cfg)["scene"]
    trainer = Trainer(cfg, tmp_path, teacher={"scene": teacher})
    collector = make_scene_collector(cfg, trainer.navigator, 1)
    scene = next(iter(collector))  # [envs, time]
    collector.shutdown()
    trainer._label_scene(scene)
    labels = scene.get(TEACHER_KEY).reshape(-1, 3, 2)
    flat = scene.reshape(-1).select(*teacher.in_keys).clone()
    expected = make_controller("orca", cfg.scene_game())(flat).get(("navigator", "action"))
    assert labels.shape == expected.shape == (2 * 8, 3, 2)
    assert torch.allclose(labels, expected.to(labels.dtype), atol=1e-5)
    assert bool((labels[..., 0] > 0.05).any()), "ORCA drives its robots towards their goals"


def test_the_ring_teacher_labels_the_ring_crossings_and_the_scene_teacher_the_rest(tmp_path):
    """``teacher.scene_ring``: on the self-play rows that are ring crossings (``("state", "ring")``)
    its commands replace ``teacher.scene``'s; every other self-play row keeps the scene teacher's."""
    from navrl.training.collectors import make_scene_collector

    ring_target = (0.5, 0.3)
    cfg = tiny_config(*SCENE, "teacher.scene_ring=ring.pt", "scene_rows.envs=8", "scene_rows.ring_share=0.5")
    teachers = {"scene": SceneTeacher(SCENE_TARGET), "scene_ring": SceneTeacher(ring_target)}
    trainer = Trainer(cfg, tmp_path, teacher=teachers)
    collector = make_scene_collector(cfg, trainer.navigator, 1)
    scene = next(iter(collector))  # [envs, time]
    collector.shutdown()
    trainer._label_scene(scene)
    ring = scene.get(("state", "ring")).reshape(-1)
    assert 0 < int(ring.sum()) < ring.numel()  # both kinds of row in 8 envs at ring_share 0.5
    labels = scene.get(TEACHER_KEY).reshape(-1, 3, 2)
    assert torch.allclose(labels[ring], torch.tensor(ring_target).expand_as(labels[ring]))
    assert torch.allclose(labels[~ring], torch.tensor(SCENE_TARGET).expand_as(labels[~ring]))
    assert bool(scene.get(TEACHER_MASK_KEY).all())


@pytest.mark.parametrize(
    "overrides",
    [
        [*SCENE, "teacher.scene_ring=ring.pt"],  # no ring crossings among the self-play rows
        [*SCENE[:-1], "scene_rows.ring_share=0.5", "teacher.scene_ring=ring.pt"],  # no scene teacher
        [*SCENE, "scene_rows.ring_share=0.5", "teacher.scene_ring=' '"],
    ],
)
def test_invalid_ring_teachers_name_their_key(overrides):
    with pytest.raises(ConfigError, match=r"teacher\.scene_ring"):
        tiny_config(*overrides)


def test_imitate_reads_the_replay_in_parts_as_it_reads_their_concatenation(tmp_path):
    import copy

    cfg = tiny_config("teacher.controller=constant", "teacher.steps=1")
    trainer = Trainer(cfg, tmp_path, teacher=ConstantTeacher())
    data = flatten_batch(_one_batch(trainer))
    trainer.learner.teacher_weight = 1.0
    trainer._label_with_teacher(data)
    samples = trainer._labelled_samples(data)
    code = torch.arange(samples.shape[0]).remainder(3).reshape(-1, 1)  # three kinds, unevenly split
    samples.set(("state", "opponent"), code)
    parts = [samples[:10], samples[10:50], samples[50:]]
    actor = trainer.modules["navigator_actor"]
    start = (copy.deepcopy(actor.state_dict()), copy.deepcopy(trainer.learner.state_dict()))
    initial = [p.detach().clone() for p in actor.parameters()]
    after = []
    for replay in (torch.cat(parts), parts):
        actor.load_state_dict(start[0])
        trainer.learner.load_state_dict(copy.deepcopy(start[1]))
        stats = trainer.learner.imitate(replay, 5, True, torch.Generator().manual_seed(0))
        after.append(([p.detach().clone() for p in actor.parameters()], stats))
    assert after[0][1]["navigator/loss_imitation_replay"] == pytest.approx(
        after[1][1]["navigator/loss_imitation_replay"]
    )
    assert all(torch.allclose(a, b, atol=1e-6) for a, b in zip(after[0][0], after[1][0], strict=True))
    moved = max(float((a - b).abs().max()) for a, b in zip(after[0][0], initial, strict=True))
    assert moved > 0  # the steps were taken


FILTERED = [*ROUTED, "teacher.routes.pursuit=navrl_robust", "teacher.filter=lidar_planner"]


def test_a_filtered_route_labels_what_the_planner_guided_by_its_teacher_commands(tmp_path):
    from navrl.baselines.lidar_planner import LidarPlanner
    from navrl.cli.train import build_teachers
    from navrl.evaluation.controllers import build_controller

    cfg = tiny_config(*FILTERED, "+teacher.filter_options.guide_slack=5.0")
    teachers = build_teachers(cfg)
    assert isinstance(teachers["pursuit"], LidarPlanner) and teachers["pursuit"].cfg.guide_slack == 5.0
    data = _labelled_batch(Trainer(cfg, tmp_path, teacher=teachers))
    rows = data[data.get(TEACHER_MASK_KEY)[..., 0, 0]]
    game = cfg.game()
    keys = teachers["pursuit"].in_keys
    guided = build_controller("lidar_planner", game, {"guide": "navrl_robust", "guide_slack": 5.0})
    expected = guided(rows.select(*keys).clone()).get(("navigator", "action"))
    torch.testing.assert_close(rows.get(TEACHER_KEY), expected)
    # The filter changes some labels and keeps others: neither the teacher's nor the planner's alone.
    policy = build_controller("navrl_robust", game)(rows.select(*keys).clone()).get(("navigator", "action"))
    kept = (expected - policy).abs().amax(-1) < 1e-6
    assert bool(kept.any()) and not bool(kept.all())


def test_an_endless_slack_leaves_the_teachers_commands():
    from navrl.cli.train import build_teachers
    from navrl.evaluation.controllers import build_controller
    from navrl.game import NavigationGame

    cfg = tiny_config(*FILTERED, "+teacher.filter_options.guide_slack=1e9")
    td = NavigationGame(cfg.game()).rollout(4)[:, -1]
    planner = build_teachers(cfg)["pursuit"]
    own = build_controller("navrl_robust", cfg.game())(td.select(*planner.in_keys).clone())
    torch.testing.assert_close(
        planner(td.clone()).get(("navigator", "action")), own.get(("navigator", "action"))
    )


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["+teacher.filter_options.guide=navrl_robust"], r"teacher\.filter_options\.guide"),
        ([*ROUTED, "teacher.routes.pursuit=navrl_robust", "+teacher.filter_options.guide_slack=5"],
         r"teacher\.filter_options=.*unless teacher\.filter"),
        (["teacher.filter=lidar_planner"], r"teacher\.filter='lidar_planner'.*unless"),
    ],
)  # fmt: skip
def test_invalid_filters_name_their_key(overrides, key):
    with pytest.raises(ConfigError, match=key):
        tiny_config(*overrides)


def test_a_filter_must_be_a_guided_planner_over_observation_teachers():
    from navrl.cli.train import build_teachers

    with pytest.raises(ConfigError, match=r"teacher\.filter='orca'.*guide option"):
        build_teachers(tiny_config(*ROUTED, "teacher.routes.pursuit=navrl_robust", "teacher.filter=orca"))
    with pytest.raises(ConfigError, match=r"teacher\.filter_options=.*guide_slack"):
        build_teachers(tiny_config(*FILTERED, "+teacher.filter_options.guide_slack=-1.0"))
    with pytest.raises(ConfigError, match=r"teacher\.filter='lidar_planner'.*oracle"):
        build_teachers(tiny_config(*ROUTED, "teacher.routes.pursuit=oracle", "teacher.filter=lidar_planner"))
    scene = build_teachers(tiny_config(*SCENE[:-1], *FILTERED[3:], "teacher.scene=navrl_robust",
                                       *ROUTED, "teacher.routes.pursuit=navrl_robust"))  # fmt: skip
    assert type(scene["scene"]).__name__ != "LidarPlanner"  # the self-play rows' teacher is not filtered
    assert type(scene["pursuit"]).__name__ == "LidarPlanner"

"""The loop: tau reaches collector workers, checkpoints resume, the CLI runs end to end."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import torch

from navrl.training import Trainer
from navrl.training.checkpoint import CheckpointError
from tests.training.conftest import TINY, tiny_config


@pytest.mark.timeout(300)
def test_tau_is_seen_inside_each_worker_process(tmp_path):
    trainer = Trainer(tiny_config("collector.workers=2", "collector.envs_per_worker=3"), tmp_path)
    collector = trainer._collector(4)
    seen = []
    try:
        for i, data in enumerate(collector):
            seen.append(data["next", "state", "tau"].reshape(2, 3, -1))  # [workers, envs, T]
            trainer.tau.set(0.75)
            collector.update_policy_weights_()
            if i == 2:
                break
    finally:
        collector.shutdown()
    first, last = seen[0], seen[-1]
    assert (first == 0).all()
    # Every worker's envs picked up 0.75 at their next reset (episodes end within the batches).
    for worker in range(2):
        assert (last[worker] == 0.75).any(), f"worker {worker} never saw the new tau"
    # tau is carried in the collected data too (the policy writes it).
    assert data["tau"].eq(0.75).all()


def test_checkpoint_resume_restores_parameters_and_counters(tmp_path):
    run = tmp_path / "a"
    trainer = Trainer(tiny_config("schedule=linear", "schedule.horizon=2"), run)
    trainer.run()
    ckpt = run / "checkpoints" / "last.pt"
    assert ckpt.is_file()
    resumed = Trainer(tiny_config("schedule=linear", "schedule.horizon=2", f"resume={ckpt}"), tmp_path / "b")
    assert (resumed.iteration, resumed.frames) == (trainer.iteration, trainer.frames) == (2, 2 * 6 * 16)
    assert float(resumed.tau.tau) == float(trainer.tau.tau) == 1.0
    for name, module in trainer.modules.items():
        for (k, a), (_, b) in zip(module.state_dict().items(), resumed.modules[name].state_dict().items()):
            assert torch.equal(a, b), (name, k)
    a = trainer.learner.learners["navigator"].optimizer.state_dict()["state"]
    b = resumed.learner.learners["navigator"].optimizer.state_dict()["state"]
    assert all(torch.equal(a[i]["exp_avg"], b[i]["exp_avg"]) for i in a)
    # Continuing to 3 iterations trains exactly one more.
    more = Trainer(
        tiny_config("iterations=3", "schedule=linear", "schedule.horizon=2", f"resume={ckpt}"), tmp_path / "c"
    )
    more.run()
    assert more.iteration == 3


def test_adaptive_schedule_advances_tau_only_while_smoothed_success_holds(tmp_path):
    over = ["iterations=4", "schedule=adaptive", "schedule.horizon=2", "schedule.smoothing=0.5"]
    # An untrained protagonist at 40 steps rarely arrives: with min_success 1 the clock only creeps
    # at its deadline pace, min_pace 0.25 of an iteration each.
    behind = ["schedule.min_success=1.0", "schedule.min_pace=0.25"]
    held = Trainer(tiny_config(*over, *behind), tmp_path / "held")
    held.run()
    # Replays the clock's rule from the logged success rates: a full iteration while the average
    # holds, min_pace of one otherwise.
    average, progress = None, 0
    for row in held.history:
        rate = row.get("success_rate")
        if rate is not None:
            average = rate if average is None else 0.5 * average + 0.5 * rate
        progress += 1 if average is not None and average >= 1.0 else 0.25
        assert row["schedule_progress"] == pytest.approx(progress)
        assert row["next_tau"] == pytest.approx(min(progress / 2, 1.0))
    perfect = all(r.get("success_rate") == 1.0 for r in held.history)
    assert held.clock.progress < held.iteration == 4 or perfect
    # Off (min_success 0), the same path is the fixed linear schedule: tau 1 after 2 iterations.
    free = Trainer(tiny_config(*over, "schedule.min_success=0"), tmp_path / "free")
    free.run()
    assert [r["schedule_progress"] for r in free.history] == [1, 2, 3, 4] and float(free.tau.tau) == 1.0
    # The clock travels with checkpoints.
    ckpt = tmp_path / "held" / "checkpoints" / "last.pt"
    resumed = Trainer(tiny_config(*over, *behind, f"resume={ckpt}"), tmp_path / "again")
    assert (resumed.clock.progress, resumed.clock.success) == (held.clock.progress, held.clock.success)


def test_progress_gate_advances_tau_once_smoothed_success_settles(tmp_path):
    over = ["iterations=4", "schedule=progress", "schedule.horizon=2", "schedule.smoothing=0.5"]
    gate = ["schedule.slow_smoothing=0.75", "schedule.max_progress=0.05", "schedule.min_pace=0.25"]
    trainer = Trainer(tiny_config(*over, *gate), tmp_path)
    trainer.run()
    # Replays the gate from the logged success rates: a full iteration while the fast and slow
    # averages are within 0.05 of each other, min_pace of one otherwise (or before any episode).
    fast = slow = None
    progress = 0.0
    for row in trainer.history:
        rate = row.get("success_rate")
        if rate is not None:
            fast = rate if fast is None else 0.5 * fast + 0.5 * rate
            slow = rate if slow is None else 0.75 * slow + 0.25 * rate
        progress += 1 if fast is not None and abs(fast - slow) <= 0.05 else 0.25
        assert row["schedule_progress"] == pytest.approx(progress)
        assert row["next_tau"] == pytest.approx(min(progress / 2, 1.0))
    if slow is not None:  # the clock's own slow average is the one replayed here
        assert trainer.clock.slow_success == pytest.approx(slow)


def test_corrupt_or_mismatched_checkpoint_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="corrupt"):
        Trainer(tiny_config(f"resume={bad}"), tmp_path / "x")
    run = tmp_path / "a"
    Trainer(tiny_config("iterations=1"), run).run()
    with pytest.raises(CheckpointError, match="does not match this config"):
        Trainer(tiny_config("model.hidden=64", f"resume={run / 'checkpoints' / 'last.pt'}"), tmp_path / "y")
    with pytest.raises(CheckpointError, match="does not exist"):
        Trainer(tiny_config(f"resume={tmp_path / 'nope.pt'}"), tmp_path / "z")


@pytest.mark.timeout(300)
def test_cli_trains_through_hydra_in_a_subprocess(tmp_path):
    run_dir = tmp_path / "run"
    env = dict(os.environ, WANDB_MODE="offline")
    cmd = [
        sys.executable,
        "-m",
        "navrl.cli.train",
        *[t for t in TINY if not t.startswith("logger")],
        "logger=csv",
        "name=clitest",
        f"hydra.run.dir={run_dir}",
    ]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=280)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "navrl-train clitest: 2 iterations" in out.stdout
    assert " torch threads" in out.stdout  # the summary line names the machine
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["iterations"] == 2 and summary["frames"] == 2 * 6 * 16
    assert 0.0 <= summary["eval_tau1"]["success_rate"] <= 1.0
    assert summary["machine"]["cores"] >= 1 and summary["machine"]["cpu"]  # which hardware it ran on
    assert (run_dir / "checkpoints" / "last.pt").is_file() and (run_dir / "policy.pt").is_file()
    assert (run_dir / ".hydra" / "config.yaml").is_file()
    assert (run_dir / "curves.png").stat().st_size > 10_000
    logs = list((run_dir / "logs").rglob("*.csv"))
    assert any(p.stem == "navigator/reward" or p.name.endswith("reward.csv") for p in logs), logs


def test_drlmaca_experiment_trains_shared_policy_without_adversaries(tmp_path):
    from navrl.config import load, to_train_config
    from tests.training.conftest import TINY

    short_scenes = ["validation.scene_episodes=2", "validation.scene_time_limit=2"]
    overrides = ["experiment=drlmaca", *TINY, "scenario.n_navigators=3", *short_scenes]
    cfg = to_train_config(load("train.yaml", overrides))
    assert cfg.scenario.layout == "random" and cfg.scenario.n_adversaries == 0
    # Selection on the robots-only scenes (no adversary entries: it never meets one).
    assert cfg.validation.opponents == [] and cfg.validation.scenes == ["swap6", "circle"]
    trainer = Trainer(cfg, tmp_path)
    assert set(trainer.modules) == {"navigator_actor", "navigator_critic"}
    before = [p.detach().clone() for p in trainer.modules["navigator_actor"].parameters()]
    summary = trainer.run()
    assert summary["frames"] == 2 * 6 * 16
    assert trainer.best is not None and (tmp_path / "best_policy.pt").is_file()  # the last iteration
    assert any(not torch.equal(a, b) for a, b in zip(before, trainer.modules["navigator_actor"].parameters()))


def test_exported_policy_reloads_with_identical_actions(tmp_path):
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from navrl.training.pretrained import load_policy
    from tests.conftest import make_env

    trainer = Trainer(tiny_config("iterations=1"), tmp_path)
    trainer.run()
    actors, cfg = load_policy(tmp_path / "policy.pt")
    assert set(actors) == {"navigator_actor", "adversary_actor"} and cfg.name == trainer.cfg.name
    td = make_env("mixed", num_envs=4, seed=3).reset()
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        for name, module in actors.items():
            a = module(td.clone())
            b = trainer.modules[name](td.clone())
            group = name.split("_")[0]
            assert torch.equal(a[group, "action"], b[group, "action"]), name
    with pytest.raises(CheckpointError, match="no shipped policy 'nope'"):
        load_policy("nope")
    from navrl.training.pretrained import ship

    files = ship(tmp_path, "tiny", tmp_path / "ship")
    names = {p.name for p in files}
    assert {"tiny.pt", "tiny.summary.json", "tiny.curves.png", "tiny.history.csv"} <= names
    assert (tmp_path / "ship" / "tiny.pt").stat().st_size < 20e6
    reloaded, _ = load_policy(tmp_path / "ship" / "tiny.pt")
    assert set(reloaded) == set(actors)


def test_a_privileged_actor_trains_reloads_and_is_refused_by_export(tmp_path):
    """model.privileged_actor: the actor reads the state in collection and in the loss, the saved
    policy reloads with the same actions, and navrl-export refuses it (a ceiling row, not a robot)."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from navrl.deploy.export import export_checkpoint
    from navrl.models.builders import PRIVILEGED_ACTOR_KEYS
    from navrl.training.pretrained import load_policy
    from tests.conftest import make_env

    trainer = Trainer(tiny_config("iterations=1", "model.privileged_actor=true"), tmp_path)
    before = [p.detach().clone() for p in trainer.modules["navigator_actor"].parameters()]
    trainer.run()
    after = list(trainer.modules["navigator_actor"].parameters())
    assert any(not torch.equal(a, b) for a, b in zip(after, before, strict=True))  # it learned
    actors, cfg = load_policy(tmp_path / "policy.pt")
    assert cfg.model.privileged_actor and set(PRIVILEGED_ACTOR_KEYS) <= set(actors["navigator_actor"].in_keys)
    td = make_env("mixed", num_envs=4, seed=3).reset()
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        a = actors["navigator_actor"](td.clone())["navigator", "action"]
        assert torch.equal(a, trainer.modules["navigator_actor"](td.clone())["navigator", "action"])
    with pytest.raises(CheckpointError, match="privileged_actor"):
        export_checkpoint(tmp_path / "policy.pt", tmp_path / "exported")


@pytest.mark.timeout(300)
def test_wandb_logger_goes_offline_without_an_account(tmp_path, monkeypatch):
    monkeypatch.delenv("WANDB_MODE", raising=False)
    monkeypatch.delenv("WANDB_API_KEY", raising=False)
    monkeypatch.setenv("WANDB_DIR", str(tmp_path))
    monkeypatch.setenv("WANDB_SILENT", "true")
    trainer = Trainer(tiny_config("iterations=1", "logger=wandb"), tmp_path)
    trainer.run()
    assert list(tmp_path.rglob("offline-run-*")), "an offline wandb run directory"

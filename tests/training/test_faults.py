"""Training survives faults (issue 14): NaN/inf updates are skipped or stop the run with the last
checkpoint intact; SIGTERM / SIGINT checkpoint and exit 0; SIGKILL at any moment, then resume,
completes with the counters of an uninterrupted run."""

from __future__ import annotations

import copy
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time

import pytest
import torch

import navrl.training.loop as loop
from navrl.training import Trainer
from navrl.training.checkpoint import load_checkpoint
from navrl.training.ppo import NonFiniteUpdateError
from tests.training.conftest import TINY, tiny_config

FRAMES_PER_ITERATION = 6 * 16  # TINY: 6 envs x horizon 16


def _poison_at(monkeypatch, trainer: Trainer, when, poison) -> None:
    """Calls ``poison(data)`` on the collected batch of every iteration where ``when(iteration)``."""
    original = loop.batch_metrics

    def metrics(data):
        if when(trainer.iteration):
            poison(data)
        return original(data)

    monkeypatch.setattr(loop, "batch_metrics", metrics)


def _all_finite(trainer: Trainer) -> bool:
    return all(bool(p.isfinite().all()) for m in trainer.modules.values() for p in m.state_dict().values())


def test_a_nan_reward_skips_those_updates_and_the_run_recovers(tmp_path, monkeypatch):
    trainer = Trainer(tiny_config("iterations=3", "checkpoint_every=1"), tmp_path)
    key = ("next", "navigator", "reward")
    _poison_at(monkeypatch, trainer, lambda it: it == 1, lambda d: d.set(key, d.get(key) * float("nan")))
    summary = trainer.run()
    skipped = [h["nonfinite_skipped_updates"] for h in trainer.history]
    assert skipped[0] == 0 and skipped[1] > 0 and skipped[2] == 0
    assert summary["iterations"] == 3 and _all_finite(trainer)
    assert torch.isfinite(torch.tensor(summary["eval_tau1"]["success_rate"]))
    saved = load_checkpoint(tmp_path / "checkpoints" / "last.pt")
    assert saved["iteration"] == 3


def test_nan_weights_stop_the_run_and_the_last_good_checkpoint_stays(tmp_path, monkeypatch):
    trainer = Trainer(
        tiny_config("iterations=6", "checkpoint_every=1", "algo.max_nonfinite_updates=2"), tmp_path
    )

    def corrupt(_data):
        with torch.no_grad():
            next(trainer.modules["navigator_actor"].parameters()).fill_(float("nan"))

    _poison_at(monkeypatch, trainer, lambda it: it == 2, corrupt)
    with pytest.raises(NonFiniteUpdateError, match=r"algo\.max_nonfinite_updates=2"):
        trainer.run()
    saved = load_checkpoint(tmp_path / "checkpoints" / "last.pt")
    assert saved["iteration"] == 2  # written before the corruption, never overwritten after
    for state in saved["modules"].values():
        assert all(bool(v.isfinite().all()) for v in state.values() if v.is_floating_point())


def test_max_nonfinite_updates_is_validated():
    from navrl.config.schema import ConfigError

    with pytest.raises(ConfigError, match=r"algo\.max_nonfinite_updates"):
        tiny_config("algo.max_nonfinite_updates=0")


def _train_cmd(run_dir, *overrides: str) -> list[str]:
    return [sys.executable, "-m", "navrl.cli.train", *TINY, f"hydra.run.dir={run_dir}", *overrides]


def _start(cmd: list[str]) -> tuple[subprocess.Popen, list[str]]:
    """Starts a training subprocess in its own session; its stderr lines collect in the list."""
    env = dict(os.environ, WANDB_MODE="offline")
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True
    )
    lines: list[str] = []

    def read() -> None:
        for line in iter(proc.stderr.readline, ""):
            lines.extend(line.replace("\r", "\n").splitlines())

    threading.Thread(target=read, daemon=True).start()
    return proc, lines


def _wait_for_iteration(lines: list[str], iteration: int, total: int, timeout: float = 200) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if any(f"| {iteration}/{total}" in line for line in list(lines)):
            return
        time.sleep(0.2)
    raise AssertionError(f"iteration {iteration} never reached:\n" + "\n".join(lines[-20:]))


@pytest.mark.timeout(600)
@pytest.mark.parametrize(
    "signum, to_group, workers",
    [(signal.SIGTERM, False, 1), (signal.SIGINT, True, 2)],
    ids=["SIGTERM-to-trainer", "Ctrl-C-to-the-process-group-with-2-workers"],
)
def test_a_stop_signal_checkpoints_and_exits_0_then_resume_finishes(tmp_path, signum, to_group, workers):
    total = 400
    run_dir = tmp_path / "run"
    # checkpoint_every beyond the run: the only checkpoint is the one the signal writes.
    overrides = (f"iterations={total}", "checkpoint_every=1000", f"collector.workers={workers}")
    proc, lines = _start(_train_cmd(run_dir, *overrides))
    _wait_for_iteration(lines, 2, total)
    sent = time.monotonic()
    (os.killpg if to_group else os.kill)(proc.pid, signum)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, "\n".join(lines[-30:])
    # It finishes the iteration under way (seconds here; longer on a loaded machine), no more.
    assert time.monotonic() - sent < 120
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["interrupted"] == signal.Signals(signum).name and "resume with" in out
    saved = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert 2 <= saved["iteration"] == summary["iterations"] < total
    assert saved["frames"] == saved["iteration"] * workers * FRAMES_PER_ITERATION
    resumed, target = tmp_path / "resumed", saved["iteration"] + 2
    rest = (f"iterations={target}", "checkpoint_every=1000", f"collector.workers={workers}")
    done = subprocess.run(
        _train_cmd(resumed, *rest, f"resume={run_dir / 'checkpoints' / 'last.pt'}"),
        capture_output=True,
        text=True,
        env=dict(os.environ, WANDB_MODE="offline"),
        timeout=400,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    final = json.loads((resumed / "summary.json").read_text())
    assert (final["iterations"], final["frames"]) == (target, target * workers * FRAMES_PER_ITERATION)


def test_resume_is_deterministic(tmp_path):
    first = Trainer(tiny_config("iterations=1", "checkpoint_every=1", "eval_episodes=0"), tmp_path / "a")
    first.run()
    ckpt = tmp_path / "a" / "checkpoints" / "last.pt"
    finals = []
    for name in ("b", "c"):
        again = Trainer(tiny_config("iterations=3", "eval_episodes=0", f"resume={ckpt}"), tmp_path / name)
        again.run()
        finals.append({k: v.clone() for m in again.modules.values() for k, v in m.state_dict().items()})
    assert finals[0].keys() == finals[1].keys()
    assert all(torch.equal(finals[0][k], finals[1][k]) for k in finals[0])


KILL_DURING_WRITE = """
import os, signal, sys
import navrl.training.checkpoint as ckpt
from navrl.cli.train import main

original, calls = ckpt.torch.save, []

def save_then_die(obj, path, *args, **kwargs):
    calls.append(path)
    if len(calls) == 3:  # the third checkpoint: half a file on disk, then SIGKILL
        with open(path, "wb") as handle:
            handle.write(b"PK\\x03\\x04 half a checkpoint")
        os.kill(os.getpid(), signal.SIGKILL)
    return original(obj, path, *args, **kwargs)

ckpt.torch.save = save_then_die
sys.argv = ["navrl-train", *sys.argv[1:]]
main()
"""


@pytest.mark.slow
@pytest.mark.timeout(1500)
def test_sigkill_at_random_moments_then_resume_completes(tmp_path):
    """5 kills at random moments plus one in the middle of a checkpoint write; each run resumes
    from whatever checkpoint survived and ends with an uninterrupted run's counters."""
    total, env = 12, dict(os.environ, WANDB_MODE="offline")
    overrides = (f"iterations={total}", "checkpoint_every=1", "eval_episodes=0")
    rng = random.Random(14)
    outcomes = []
    for trial in range(6):
        run_dir = tmp_path / f"trial{trial}"
        last = run_dir / "checkpoints" / "last.pt"
        if trial < 5:
            proc, lines = _start(_train_cmd(run_dir, *overrides))
            # A random iteration, then a random moment inside the next one (collection, update
            # or the checkpoint write that ends it).
            _wait_for_iteration(lines, rng.randint(1, total - 2), total)
            time.sleep(rng.uniform(0.0, 0.5))
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        else:
            cmd = [sys.executable, "-c", KILL_DURING_WRITE, *TINY, f"hydra.run.dir={run_dir}", *overrides]
            killed = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=400)
            assert killed.returncode == -signal.SIGKILL, killed.stderr[-2000:]
            assert load_checkpoint(last)["iteration"] == 2  # the half-written third one never replaced it
        survived = load_checkpoint(last)["iteration"] if last.exists() else 0
        resume = [f"resume={last}"] if last.exists() else []
        done = subprocess.run(
            _train_cmd(run_dir / "resumed", *overrides, *resume),
            capture_output=True,
            text=True,
            env=env,
            timeout=400,
        )
        assert done.returncode == 0, done.stderr[-2000:]
        final = load_checkpoint(run_dir / "resumed" / "checkpoints" / "last.pt")
        assert (final["iteration"], final["frames"]) == (total, total * FRAMES_PER_ITERATION)
        outcomes.append(survived)
    print("iterations that survived each kill:", outcomes)
    assert all(0 <= it < total for it in outcomes), outcomes


def _weights(trainer: Trainer) -> dict[str, torch.Tensor]:
    return {f"{n}.{k}": v.clone() for n, m in trainer.modules.items() for k, v in m.state_dict().items()}


def test_sigterm_mid_update_abandons_it_and_checkpoints_the_last_whole_iteration(tmp_path):
    """A stop that lands inside an update does not wait for it: weights, optimisers and counters
    go back to the end of the previous iteration, which is what last.pt holds; resume finishes."""
    trainer = Trainer(tiny_config("iterations=5", "checkpoint_every=1000", "eval_episodes=0"), tmp_path / "a")
    original, original_update, seen = trainer.learner._step, trainer.learner.update, {"steps": 0}

    def update(*args, **kwargs):
        if trainer.iteration == 2:  # the update of iteration 3 begins: iteration 2's state
            seen["weights"] = _weights(trainer)
            seen["optimizers"] = copy.deepcopy(trainer.learner.state_dict())
            seen["generator"] = trainer.generator.get_state()
        return original_update(*args, **kwargs)

    def step_then_signal(learner, batch, *rest):
        if trainer.iteration == 2:
            seen["steps"] += 1
            if seen["steps"] == 3:
                os.kill(os.getpid(), signal.SIGTERM)  # the handler sets the flag; the next check sees it
        return original(learner, batch, *rest)

    trainer.learner._step, trainer.learner.update = step_then_signal, update
    summary = trainer.run()
    assert summary["interrupted"] == "SIGTERM" and summary["iterations"] == 2
    assert summary["machine"]["cores"] >= 1  # the interrupted part's figures name their host too
    # It stopped at the next minibatch, not after all epochs (TINY: 3 minibatches an epoch, 2 groups).
    assert seen["steps"] < trainer.cfg.algo.epochs * 3 * len(trainer.learner.trained_groups)
    saved = load_checkpoint(tmp_path / "a" / "checkpoints" / "last.pt")
    assert (saved["iteration"], saved["frames"]) == (2, 2 * FRAMES_PER_ITERATION)
    flat = {f"{n}.{k}": v for n, m in saved["modules"].items() for k, v in m.items()}
    assert flat.keys() == seen["weights"].keys()
    assert all(torch.equal(flat[k], seen["weights"][k]) for k in flat)
    assert torch.equal(saved["rng"]["trainer"], seen["generator"])
    for group, state in seen["optimizers"].items():
        for index, moments in state["state"].items():
            for name, value in moments.items():
                assert torch.equal(saved["optimizers"][group]["state"][index][name], value), (group, name)
    resumed = Trainer(
        tiny_config(
            "iterations=4", "eval_episodes=0", f"resume={tmp_path / 'a' / 'checkpoints' / 'last.pt'}"
        ),
        tmp_path / "b",
    )
    final = resumed.run()
    assert (final["iterations"], final["frames"]) == (4, 4 * FRAMES_PER_ITERATION)


def test_a_validation_due_when_stopped_runs_first_on_resume(tmp_path):
    validation = (
        "validation.every=2",
        "validation.start_tau=0",
        "validation.episodes=1",
        "validation.scene_episodes=1",
        "validation.time_limit=2",
        "validation.scene_time_limit=2",
    )
    trainer = Trainer(
        tiny_config("iterations=6", "checkpoint_every=1000", "eval_episodes=0", *validation), tmp_path
    )
    original = trainer.learner.update

    def update_then_signal(*args, **kwargs):
        stats = original(*args, **kwargs)
        if trainer.iteration == 1:  # the update of iteration 2 is done: a stop now skips its validation
            os.kill(os.getpid(), signal.SIGTERM)
        return stats

    trainer.learner.update = update_then_signal
    assert trainer.run()["iterations"] == 2
    saved = load_checkpoint(tmp_path / "checkpoints" / "last.pt")
    assert "validation/score" not in saved["history"][-1] and saved["validation_best"] is None
    resumed = Trainer(
        tiny_config(
            "iterations=3", "eval_episodes=0", *validation, f"resume={tmp_path / 'checkpoints' / 'last.pt'}"
        ),
        tmp_path / "r",
    )
    resumed.run()
    scored = [h["iteration"] for h in resumed.history if "validation/score" in h]
    assert scored == [2, 3] and resumed.best["iteration"] in (2, 3)
